"""Singularities of a closed-chain mechanism from SVDs of its DART Jacobians.

The map of the sidecar's ``[singularities] rows`` (a selection of ``wx wy wz vx vy vz`` of the end
effector, world frame, translational rows divided by ``length_scale`` so the matrix is
dimensionless) through the loops: ``J_c = J_act − J_dep A_dep⁺ A_act`` (:meth:`Mechanism.closed_jacobian`),
plus the dependent block ``A_dep`` of the loop-closure Jacobian (singular where the passive joints
lose the closure: the five-bar's flattened parallelogram).

A document's closed-form singular set is a ``[[singularities.sets]]`` entry: the joint ``vary``
is predicted singular at ``value_deg`` or at ``q[equals] + offset_deg``. At each of ``samples``
random closed configurations the analysis walks ``vary`` (continuation, closing the loops at each
step) to a bracket of ±``bracket_deg`` around the prediction and finds the singular value
numerically: the sign change of det J_c (square maps, Brent's method) or the minimum of
σ_min/σ_max (others); it reports the largest distance to the prediction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from hiro.mechanism import Mechanism, MechanismError

ROWS = {"wx": 0, "wy": 1, "wz": 2, "vx": 3, "vy": 4, "vz": 5}


def _table(mech: Mechanism) -> dict:
    t = mech.spec.raw.get("singularities")
    if not isinstance(t, dict):
        raise MechanismError(f"{mech.spec.sidecar}: no [singularities] table (rows, length_scale, sets)")
    if mech.spec.end_effector is None:
        raise MechanismError(f"{mech.spec.sidecar}: [mechanism] end_effector is needed for singularities")
    return t


def closed_map(mech: Mechanism, rows: list[str], length_scale: float) -> np.ndarray:
    """The dimensionless closed-chain Jacobian of the end effector (len(rows) × n_independent)."""
    for r in rows:
        if r not in ROWS:
            raise MechanismError(f"{mech.spec.sidecar}: [singularities] rows: {r!r} is not one of {', '.join(ROWS)}")
    link, off = mech.spec.end_effector
    J = mech.closed_jacobian(mech.body_jacobian(link, off))
    J = J[[ROWS[r] for r in rows]]
    scale = np.array([1.0 / length_scale if r.startswith("v") else 1.0 for r in rows])
    return J * scale[:, None]


def measure(J: np.ndarray) -> float:
    """det for square maps, else σ_min/σ_max."""
    if J.shape[0] == J.shape[1]:
        return float(np.linalg.det(J))
    s = np.linalg.svd(J, compute_uv=False)
    return float(s[-1] / max(s[0], 1e-300))


@dataclass
class SetCheck:
    name: str
    vary: str
    samples: int
    found_deg: list[float]
    predicted_deg: list[float]
    sigma_ratio_at_found: list[float]
    failed: int = 0

    @property
    def max_error_deg(self) -> float:
        e = [abs(_wrap(f - p)) for f, p in zip(self.found_deg, self.predicted_deg)]
        return max(e) if e else float("nan")

    def as_dict(self) -> dict:
        return {"name": self.name, "vary": self.vary, "samples": self.samples, "found": len(self.found_deg),
                "failed": self.failed, "max_error_deg": self.max_error_deg,
                "max_sigma_ratio_at_found": max(self.sigma_ratio_at_found) if self.sigma_ratio_at_found else None,
                "examples": [{"predicted_deg": p, "found_deg": f} for p, f in list(zip(self.predicted_deg, self.found_deg))[:3]]}


def _wrap(d: float) -> float:
    return (d + 180.0) % 360.0 - 180.0


@dataclass
class SingularReport:
    rows: list[str]
    length_scale: float
    nominal_sigma: list[float]
    nominal_sigma_dep: list[float]
    sets: list[SetCheck] = field(default_factory=list)

    def as_dict(self) -> dict:
        return {"rows": self.rows, "length_scale_m": self.length_scale, "nominal_singular_values": self.nominal_sigma,
                "nominal_condition_number": self.nominal_sigma[0] / self.nominal_sigma[-1] if self.nominal_sigma[-1] > 0 else "inf",
                "nominal_singular_values_A_dep": self.nominal_sigma_dep,
                "sets": [s.as_dict() for s in self.sets]}


def _walk(mech: Mechanism, j: int, target: float, step: float = math.radians(2.0)) -> float:
    """Move independent coordinate index ``j`` (into ``mech.act``) to ``target`` in small steps,
    closing the loops after each; returns the final closure residual."""
    q = mech.q()
    cur = q[mech.act[j]]
    n = max(1, int(math.ceil(abs(target - cur) / step)))
    err = 0.0
    for v in np.linspace(cur, target, n + 1)[1:]:
        qa = mech.q()[mech.act]
        qa[j] = v
        err = mech.close(qa)
    return err


def _eval(mech: Mechanism, j: int, v: float, rows, L) -> float:
    qa = mech.q()[mech.act]
    qa[j] = v
    if mech.close(qa) > 1e-9:
        return float("nan")
    return measure(closed_map(mech, rows, L))


def singularities(mech: Mechanism, *, samples: int | None = None, seed: int = 0) -> SingularReport:
    t = _table(mech)
    rows = list(t.get("rows", ["vx", "vy", "vz"]))
    L = float(t.get("length_scale", 1.0))
    if not L > 0:
        raise MechanismError(f"{mech.spec.sidecar}: [singularities] length_scale must be > 0")
    n_samples = int(samples if samples is not None else t.get("samples", 8))
    spread = math.radians(float(t.get("sample_deg", 60.0)))
    bracket = math.radians(float(t.get("bracket_deg", 15.0)))
    q0 = mech.q()
    J0 = closed_map(mech, rows, L)
    s0 = np.linalg.svd(J0, compute_uv=False).tolist()
    sd = np.linalg.svd(mech.loop_jacobian()[:, mech.dep], compute_uv=False).tolist() if mech.spec.loops else []
    rep = SingularReport(rows, L, s0, sd)
    rng = np.random.default_rng(seed)
    act_names = list(mech.spec.actuated)
    for st in t.get("sets", []):
        vary = st.get("vary")
        if vary not in act_names:
            raise MechanismError(f"{mech.spec.sidecar}: [[singularities.sets]] vary {vary!r} is not an independent joint")
        j = act_names.index(vary)
        srows = list(st.get("rows", rows))
        chk = SetCheck(str(st.get("name", vary)), vary, n_samples, [], [], [])
        for _ in range(n_samples):
            mech.set_q(q0)
            mech.close()
            qa = q0[mech.act] + rng.uniform(-spread, spread, len(mech.act))
            qa[j] = q0[mech.act][j]
            # walk each independent coordinate from the nominal configuration to the sample
            ok = True
            for k in range(len(qa)):
                if k != j and _walk(mech, k, qa[k]) > 1e-9:
                    ok = False
            if "equals" in st:
                pred = mech.q()[mech.index[st["equals"]]] + math.radians(float(st.get("offset_deg", 0.0)))
            else:
                pred = math.radians(float(st["value_deg"]))
            # bring `vary` next to the prediction on the side it comes from
            cur = mech.q()[mech.act[j]]
            pred = cur + math.radians(_wrap(math.degrees(pred - cur)))
            side = math.copysign(1.0, cur - pred) if abs(cur - pred) > 1e-12 else 1.0
            a = pred + side * bracket
            if not ok or _walk(mech, j, a) > 1e-9:
                chk.failed += 1
                continue
            b = pred - side * bracket
            fa = _eval(mech, j, a, srows, L)
            state = mech.q()
            if len(srows) == len(mech.act):
                # continuation across the set: evaluate b by walking, then Brent from the walked states
                _walk(mech, j, b)
                fb = _eval(mech, j, b, srows, L)
                if not (np.isfinite(fa) and np.isfinite(fb)) or fa * fb > 0:
                    chk.failed += 1
                    continue
                mech.set_q(state)

                def f(v):
                    _walk(mech, j, v, step=math.radians(0.5))
                    return _eval(mech, j, v, srows, L)
                root = brentq(f, min(a, b), max(a, b), xtol=1e-12) if a < b else brentq(f, b, a, xtol=1e-12)
            else:
                def g(v):
                    _walk(mech, j, v, step=math.radians(0.5))
                    return _eval(mech, j, v, srows, L)
                root = minimize_scalar(g, bounds=(min(a, b), max(a, b)), method="bounded",
                                       options={"xatol": 1e-10}).x
            _walk(mech, j, root, step=math.radians(0.5))
            J = closed_map(mech, srows, L)
            s = np.linalg.svd(J, compute_uv=False)
            chk.sigma_ratio_at_found.append(float(s[-1] / s[0]))   # σ_min/σ_max at the found root
            chk.found_deg.append(math.degrees(root))
            chk.predicted_deg.append(math.degrees(pred))
        rep.sets.append(chk)
    mech.set_q(q0)
    mech.close()
    return rep
