"""The displayable stiffness of a sampled virtual wall, 1-DOF linear theory (eigenvalues of the
discrete closed loop): K_max(B) for the HIRO force loop along the surface normal at the knife's
working point (or along the tweezers' tip gap).

Model (all along the normal n, forces on the tool positive along n, x the working point's
displacement from its equilibrium, linearised about the hold of ``hiro stiffness``)::

    finger side  m_f ẍ = u − f_s − b_p ẋ                 (the device's reflected finger inertia,
                                                           the plant's viscous joint friction)
    tool side    m_t ẍ = f_s + F_h                       (knife body, balls, the hand's fingertips
                                                           moving with the grip)
    hand         F_h = K_g (x_h − x) + B_g (ẋ_h − ẋ)      (grip impedance, hand mass m_h held by
                 m_h ẍ_h = −K_a x_h − B_a ẋ_h − F_h        the arm impedance to a still reference)

m_f and m_t are joined rigidly (the ball joints), so (m_f + m_t) ẍ = u − b_p ẋ + F_h and the
contact force through the sensor is f_s = m_t ẍ − F_h. The controller runs every T [s] on the
state it reads at t_k = kT (the wall position x_k, the velocity v_k = q̇-measured, or the backward
difference (x_k − x_{k−1})/T, and the sensor reading f_s of the plant's last sub-step)::

    F_d,k = −K x_k − B v_k                               (the virtual wall, eq. of environment.py)
    e_k   = F_d,k − f_s,k
    I_k+1 = I_k + K2 T e_k                               (eq. 25's integral, updated before use)
    u_k   = F_d,k + K1 e_k + I_k+1 − c_s v_k             (eq. 25: c_s the K3 joint damping mapped
                                                           to the working point)

u is held over the period (zero-order hold). The plant integrates with N sub-steps of h = T/N by
DART's scheme, semi-implicit Euler (v ← v + h a(x, v), x ← x + h v), the explicit forces (b_p ẋ,
F_h, the hand's arm) re-evaluated each sub-step. N = 1 is the plant of ``hiro simulate``; N → ∞
is a continuous plant behind a ZOH, the physics of a real device.

The period map z_{k+1} = Φ(K, B) z_k (z = [x, v, x_h, v_h, I, f_s, x_prev]) is built numerically
(the map applied to the unit vectors) and the wall is stable when the spectral radius ρ(Φ) < 1.
:func:`k_max` finds the largest stable K on [0, k_hi] (a scan, then bisection on the first change).

Closed forms this reproduces (the tests check them):

* massless device (m_f + m_t ≪ b_p T), physical damping b_p, B on the backward difference, no
  force loop: x_{k+1} = x_k + (T/b) u_k gives z² − (1 − KT/b − B/b) z − B/b, Jury P(−1) > 0:
  **K < 2 (b − B)/T** (the sampled-wall bound of Colgate & Schenkel, falling with B);
* a mass m, no physical damping, sampled damping c on the measured velocity, N → ∞ (exact ZOH):
  Φ = [[1 − KT²/2m, T − cT²/2m], [−KT/m, 1 − cT/m]], det Φ = 1 − cT/m + KT²/2m, so
  **K < 2c/T** while c < 2m/T (damping *raises* the boundary: the Gil et al. 2004 trend);
* the same mass on the N = 1 semi-implicit plant: det Φ = 1 − cT/m (no K term: the symplectic
  step injects no sampling energy) and P(−1) = 4 − KT²/m − 2cT/m > 0: **K < 4m/T² − 2c/T**,
  the integrator's own limit ω T < 2, *falling* with c (the trend ``hiro stiffness`` measured on
  the N = 1 plant).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

# state indices
X, V, XH, VH, INT, FS, XP, U = range(8)
NS = 8


@dataclass(frozen=True)
class Loop1D:
    """The 1-DOF loop's parameters (module docstring), SI units."""

    m_f: float                 # [kg] finger-side inertia at the working point (upstream of the sensor)
    m_t: float                 # [kg] tool-side inertia (knife, balls, fingertips held rigidly)
    b_p: float = 0.0           # [N s/m] physical viscous damping in the plant (finger joints)
    c_s: float = 0.0           # [N s/m] the controller's K3 damping mapped to the working point
    K1: float = 0.0            # [-] eq. 25 proportional force gain
    K2: float = 0.0            # [1/s] eq. 25 integral gain
    m_h: float = 0.0           # [kg] hand mass behind the grip (0: no hand)
    K_g: float = 0.0           # [N/m] grip stiffness
    B_g: float = 0.0           # [N s/m] grip damping
    K_a: float = 0.0           # [N/m] operator's arm stiffness (hand to the still reference)
    B_a: float = 0.0           # [N s/m]
    T: float = 1e-3            # [s] control period
    substeps: int = 1          # N: plant sub-steps per period
    velocity: str = "measured"  # "measured" (q̇ of the plant) or "difference" ((x_k − x_{k−1})/T)

    def __post_init__(self):
        if not (self.m_f + self.m_t > 0 and self.T > 0 and self.substeps >= 1):
            raise ValueError("Loop1D: m_f + m_t > 0, T > 0 and substeps >= 1 required")
        if self.velocity not in ("measured", "difference"):
            raise ValueError(f"Loop1D.velocity must be 'measured' or 'difference', got {self.velocity!r}")


def _substep_matrix(p: Loop1D) -> np.ndarray:
    """One semi-implicit Euler sub-step of h = T/N on z (u held), as an NS×NS matrix."""
    h = p.T / p.substeps
    m = p.m_f + p.m_t
    S = np.eye(NS)
    # F_h = K_g (x_h − x) + B_g (v_h − v), as a row over z
    Fh = np.zeros(NS)
    if p.m_h > 0:
        Fh[XH] += p.K_g; Fh[X] -= p.K_g; Fh[VH] += p.B_g; Fh[V] -= p.B_g
    a = np.zeros(NS)                        # the device's acceleration, a row over z
    a[U] = 1.0 / m
    a[V] -= p.b_p / m
    a += Fh / m
    S[V] = S[V] + h * a                     # v' = v + h a
    S[X] = S[X] + h * S[V]                  # x' = x + h v'
    if p.m_h > 0:
        ah = np.zeros(NS)
        ah[XH] -= p.K_a / p.m_h; ah[VH] -= p.B_a / p.m_h
        ah -= Fh / p.m_h
        S[VH] = S[VH] + h * ah
        S[XH] = S[XH] + h * S[VH]
    # the sensor's reading after this sub-step: f_s = m_t a − F_h (over the sub-step)
    S[FS] = p.m_t * a - Fh
    return S


def period_matrix(p: Loop1D, K: float, B: float) -> np.ndarray:
    """Φ (NS×NS): the controller's tick at t_k followed by the N plant sub-steps."""
    C = np.eye(NS)
    vrow = np.zeros(NS)
    if p.velocity == "measured":
        vrow[V] = 1.0
    else:
        vrow[X] = 1.0 / p.T
        vrow[XP] = -1.0 / p.T
    Fd = -K * np.eye(NS)[X] - B * vrow
    e = Fd - np.eye(NS)[FS]
    Inew = np.eye(NS)[INT] + p.K2 * p.T * e
    C[INT] = Inew
    C[U] = Fd + p.K1 * e + Inew - p.c_s * np.eye(NS)[V]
    C[XP] = np.eye(NS)[X]                  # x_{k} remembered for the next difference
    S = np.linalg.matrix_power(_substep_matrix(p), p.substeps)
    return S @ C


def active_states(p: Loop1D) -> list[int]:
    """The states that take part: the integral only with K2 > 0, the hand only with m_h > 0, the
    previous position only with the backward difference (an unused state is a spurious eigenvalue 1)."""
    s = [X, V, FS, U]
    if p.K2 > 0:
        s.append(INT)
    if p.m_h > 0:
        s += [XH, VH]
    if p.velocity == "difference":
        s.append(XP)
    return sorted(s)


def spectral_radius(p: Loop1D, K: float, B: float) -> float:
    """ρ(Φ) over the active states."""
    a = active_states(p)
    return float(np.max(np.abs(np.linalg.eigvals(period_matrix(p, K, B)[np.ix_(a, a)]))))


def stable(p: Loop1D, K: float, B: float, tol: float = 1e-12) -> bool:
    return spectral_radius(p, K, B) < 1.0 - tol


def k_max(p: Loop1D, B: float, k_hi: float = 1e6, n_scan: int = 400, rel: float = 1e-6) -> float:
    """The largest K in [0, k_hi] [N/m] below which the wall is stable for this B: 0 when K → 0⁺
    is already unstable (B beyond the damping limit), ``k_hi`` when nothing in the range is
    unstable. A scan of ``n_scan`` points, then bisection on the first stable → unstable change."""
    ks = np.linspace(0.0, k_hi, n_scan + 1)
    ks[0] = 1e-4 * k_hi
    prev = ks[0]
    if not stable(p, prev, B):
        return 0.0
    for k in ks[1:]:
        if not stable(p, k, B):
            lo, hi = prev, k
            while hi - lo > rel * hi:
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if stable(p, mid, B) else (lo, mid)
            return float(lo)
        prev = k
    return float(k_hi)


def damping_limit(p: Loop1D, K: float = 1.0, B_hi: float = 1e3, rel: float = 1e-6) -> float:
    """The largest virtual damping B [N s/m] stable at a small K (the B ≲ m/T limit)."""
    if not stable(p, K, 0.0):
        return 0.0
    lo, hi = 0.0, B_hi
    if stable(p, K, hi):
        return hi
    while hi - lo > rel * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(p, K, mid) else (lo, mid)
    return float(lo)


def curve(p: Loop1D, dampings, k_hi: float = 1e6) -> list[float]:
    """K_max(B) for each B of ``dampings`` [N/m]."""
    return [k_max(p, float(B), k_hi) for B in dampings]


def with_substeps(p: Loop1D, n: int) -> Loop1D:
    return replace(p, substeps=int(n))


def loop_from_model(fingers, params=None, control=None, substeps: int = 1, hand: bool = True,
                    tool: str = "knife") -> tuple[Loop1D, dict]:
    """The 1-DOF loop of the tool at its nominal pose, reduced from the controller's DART model.

    The environment's coordinate s has ṡ = dᵀ v_tool (:func:`hiro.analyses.stiffness.env_direction`:
    the blade tip along the surface normal n, d = D_pᵀ n; the tweezers' tip gap).
    The mode: the tool's acceleration under a unit generalised force along d,
    φ = M⁻¹ d scaled so that dᵀφ = 1 (M the tool-space
    inertia, the fingers' through the closed chain, Aᵀ M_F A with A = J_CF⁻¹ D_tool, plus the
    knife's Sᵀ M_tool S and the operator's fingertips at the grip). Every element is projected on
    φ (Rayleigh): m = φᵀMφ = 1/(dᵀM⁻¹d), b = φᵀBφ; the grip impedance acts on the grip
    origin's translation g = φ[:3] (per unit motion of s), so the hand's mass, grip and arm
    impedances enter scaled by |g|²; the operator's rotational damping B_rot by |φ[3:6]|², its
    pinch damping B_pinch (tweezers) by φ[6]². The grounded springs K_rot, K_pinch are left out
    (a few hundred N/m along s at most, physical, not sampled).
    The arm is taken as rigid (it is position-held at 6 Hz and is far heavier). Returns the
    :class:`Loop1D` and the projected numbers (a dict, for the report)."""
    from hiro.control.controller import load_control_params
    from hiro.control.model import ControlModel
    from hiro.params import load_params, value

    from hiro.analyses.stiffness import env_direction

    P = params if params is not None else load_params()
    C = control if control is not None else load_control_params()
    m = ControlModel(tool, fingers, params=P)
    m.update(m.q0, np.zeros(m.ndof))
    Mrob = m.robot.getMassMatrix()
    n3 = 3 * m.n
    Jcf, MF = np.zeros((n3, n3)), np.zeros((n3, n3))
    for i in range(m.n):
        Jcf[3 * i:3 * i + 3, 3 * i:3 * i + 3] = m.Jc[i]
        idx = m.fdofs[i]
        MF[3 * i:3 * i + 3, 3 * i:3 * i + 3] = Mrob[np.ix_(idx, idx)]
    A = np.linalg.solve(Jcf, m.D_tool)                 # q̇_F = A v_tool
    M_f = A.T @ MF @ A
    S = m._S
    M_k = S.T @ m.tool.skel.getMassMatrix() @ S
    m_tip = float(value(C, "operator.fingertip_mass")) if hand and "operator.fingertip_mass" in C else 0.0
    root = m.tool.root                                 # the fingertips sit at the grip body's COM (as in the plant)
    Dc = m.point_map(root.getName(), np.asarray(root.getLocalCOM(), float))
    M_h = m_tip * Dc.T @ Dc
    d = env_direction(m, tool)
    M = M_f + M_k + M_h
    phi = np.linalg.solve(M, d)
    phi /= d @ phi
    g2 = float(phi[:3] @ phi[:3])
    w2 = float(phi[3:6] @ phi[3:6])
    AtA = A.T @ A
    d_plant = float(np.mean(value(P, "finger.damping")))
    K3 = float(value(C, "finger.K3"))
    op = {k: float(value(C, f"operator.{k}")) for k in ("mass", "K_arm", "B_arm", "K_grip", "B_grip", "B_rot", "B_pinch")}
    p2 = float(phi[6:] @ phi[6:]) if phi.size > 6 else 0.0
    numbers = {"m_f": float(phi @ M_f @ phi), "m_t": float(phi @ (M_k + M_h) @ phi),
               "m_knife": float(phi @ M_k @ phi), "m_fingertips": float(phi @ M_h @ phi),
               "b_plant": d_plant * float(phi @ AtA @ phi), "c_K3": K3 * float(phi @ AtA @ phi),
               "grip_gain": g2, "rot_gain": w2}
    kw = dict(m_f=numbers["m_f"], m_t=numbers["m_t"], b_p=numbers["b_plant"], c_s=numbers["c_K3"],
              K1=float(value(C, "finger.K1")), K2=float(value(C, "finger.K2")), T=float(value(P, "control.period")),
              substeps=int(substeps))
    if hand:
        kw["b_p"] += op["B_rot"] * w2 + op["B_pinch"] * p2
        kw.update(m_h=op["mass"] * g2, K_g=op["K_grip"] * g2, B_g=op["B_grip"] * g2,
                  K_a=op["K_arm"] * g2, B_a=op["B_arm"] * g2)
        numbers.update({"b_rot": op["B_rot"] * w2, "b_pinch": op["B_pinch"] * p2, "m_hand": kw["m_h"], "K_grip": kw["K_g"], "B_grip": kw["B_g"]})
    return Loop1D(**kw), numbers
