"""Standard errors of the named causes' parameters: how closely these data fix each number.

A cause's parameters are functions ``p = P(θ)`` of its linear parameters θ (k,)
(:meth:`EffectType.params`). The data fix θ through a residual ``e(θ)`` (n,) whose Jacobian is
``J = ∂e/∂θ`` (n, k); with a residual variance ``s²`` and an *effective* sample size ``n_eff``
(the residual is not white: :func:`hiro.analyses.diagnosis.noise.effective_n`, the same count the
information criterion uses) the covariance is the least-squares one inflated by ``n / n_eff``::

    Cov θ ≈ (n / n_eff) s² (Jᵀ J)⁻¹                                   (1)
    Cov p ≈ D Cov θ Dᵀ,   D = ∂P/∂θ  (delta method, central differences)  (2)

and the standard error of each parameter is the square root of the diagonal of (2). (1) is exact
for white noise (``n_eff = n``) and, for a correlated residual, the usual long-run-variance
correction when the regressors vary slowly against the noise's correlation time (it errs large
otherwise). The residual and its Jacobian are

* **torque** (an actuated log): the extended model's exact residual on the fit rows, each joint
  column weighted by its noise scale ``1/σ_j``, and the candidates' own regressors (they are the
  first-order Jacobian of the residual); (1) is applied per column as a sandwich,
  ``A⁻¹ B A⁻¹`` with ``A = Σ_j Φ_jᵀΦ_j/σ_j²`` and ``B = Σ_j (n/n_eff,j) s_j² Φ_jᵀΦ_j/σ_j⁴``
  (:func:`torque_covariance`);
* **forward simulation** (a passive log, where the causes are chosen on the motion): the
  forward-simulation error of the fit part [rad] and its Jacobian by central differences over θ
  (:func:`forward_covariance`; ``2k`` replays).

What this does not include: a bias from a model that is wrong elsewhere (a cause missing, the
plant's geometry), the choice of the set itself, and a bound that is active (a parameter at its
physical limit gets the standard error of the unconstrained problem). It says how sure these data
are *given the named model*; the held-out gain says whether the model is right.
"""

from __future__ import annotations

import math

import numpy as np

#: Relative step of the central differences of the forward-simulation Jacobian and of the delta method.
REL_STEP = 1e-3
#: Fit rows (evenly thinned) on which the stated tolerances' shifts are computed: each tolerance
#: is one inverse-dynamics pass, and the torques it moves are smooth in the state.
MODEL_ROWS = 60


def inflated_covariance(J: np.ndarray, e: np.ndarray, n_eff: float) -> np.ndarray | None:
    """(1): ``(n/n_eff) s² (JᵀJ)⁻¹`` (k, k) for a residual ``e`` (n,) with Jacobian ``J`` (n, k),
    ``s² = eᵀe/(n−k)``; ``None`` when ``JᵀJ`` is singular or there are no spare rows."""
    n, k = J.shape
    if n <= k or not np.isfinite(J).all() or not np.isfinite(e).all():
        return None
    s2 = float(e @ e) / (n - k)
    A = J.T @ J
    if np.linalg.cond(A) > 1e14:
        return None
    return (n / max(1.0, min(float(n), n_eff))) * s2 * np.linalg.inv(A)


def _columns(phis: list[np.ndarray], cols: list[np.ndarray]):
    """Yield ``(j, X_j)``: joint column ``j`` and the stacked regressors (n, Σk_i) that reach it."""
    n = phis[0].shape[0]
    sizes = [p.shape[2] for p in phis]
    K = sum(sizes)
    for j in np.unique(np.concatenate([np.asarray(c, int) for c in cols])):
        X = np.zeros((n, K))
        o = 0
        for p, c, k in zip(phis, cols, sizes):
            c = list(np.asarray(c, int))
            if j in c:
                X[:, o:o + k] = p[:, c.index(j), :]
            o += k
        if np.any(X):
            yield int(j), X


def _inverse(A: np.ndarray) -> np.ndarray | None:
    return None if (not np.isfinite(A).all() or np.linalg.cond(A) > 1e14) else np.linalg.inv(A)


def torque_covariance(phis: list[np.ndarray], cols: list[np.ndarray], r: np.ndarray, sigma: np.ndarray,
                      n_eff: np.ndarray) -> np.ndarray | None:
    """The sandwich form of (1) for causes fitted jointly on a torque residual.

    ``phis[i]``: cause i's regressor on the fit rows (n, len(cols[i]), k_i); ``cols[i]``: the joint
    columns it touches; ``r`` (n, n_dof): the extended model's residual on the fit rows [N·m];
    ``sigma`` (n_dof,): the noise scale the fit weighted by; ``n_eff`` (n_dof,): the effective
    sample size of each column. Returns the covariance of the stacked θ (Σk_i, Σk_i)."""
    n = r.shape[0]
    K = sum(p.shape[2] for p in phis)
    A = np.zeros((K, K))
    B = np.zeros((K, K))
    for j, X in _columns(phis, cols):
        w2 = 1.0 / sigma[j] ** 2
        G = X.T @ X
        A += w2 * G
        B += (n / max(1.0, min(float(n), float(n_eff[j])))) * float(np.mean(r[:, j] ** 2)) * w2 * w2 * G
    Ai = _inverse(A)
    return None if Ai is None else Ai @ B @ Ai


def model_covariance(phis: list[np.ndarray], cols: list[np.ndarray], sigma: np.ndarray,
                     sensitivities) -> np.ndarray | None:
    """The covariance of the stacked θ from the model's *stated* tolerances (GUM type B): a
    stated parameter ``p_i`` (a link's inertia, a joint's offset; :mod:`hiro.analyses.diagnosis.tolerance`)
    off by ``δp_i`` leaves the residual ``δp_i ∂τ/∂p_i``, which the weighted fit turns into the
    shift ``s_i δp_i``, ``s_i = A⁻¹ Σ_j Φ_jᵀ (∂τ_j/∂p_i) / σ_j²``. With ``δp_i`` uniform within
    ``±ε_i`` (standard deviation ``ε_i/√3``, the way the adversarial plant is drawn) and
    independent: ``Cov = Σ_i (ε_i²/3) s_i s_iᵀ``. ``sensitivities``: ``[(ε_i, ∂τ/∂p_i (n, n_dof))]``
    on the rows of ``phis``."""
    K = sum(p.shape[2] for p in phis)
    A = np.zeros((K, K))
    blocks = list(_columns(phis, cols))
    for j, X in blocks:
        A += X.T @ X / sigma[j] ** 2
    Ai = _inverse(A)
    if Ai is None:
        return None
    C = np.zeros((K, K))
    for eps, dtau in sensitivities:
        s = Ai @ sum(X.T @ dtau[:, j] / sigma[j] ** 2 for j, X in blocks)
        C += (eps ** 2 / 3.0) * np.outer(s, s)
    return C


def _central_steps(theta: np.ndarray):
    """Yield ``(i, θ + h e_i, θ − h e_i, h)``, ``h`` = :data:`REL_STEP` × ``|θ_i|`` (a floor of 1e-9)."""
    for i in range(len(theta)):
        h = REL_STEP * max(abs(theta[i]), 1e-9)
        up, dn = theta.copy(), theta.copy()
        up[i] += h
        dn[i] -= h
        yield i, up, dn, h


def param_errors(params_of, theta: np.ndarray, cov: np.ndarray, names) -> dict[str, float]:
    """(2): the standard error of each parameter in ``names`` of ``params_of(θ) -> dict``, from the
    covariance ``cov`` (k, k) of θ (k,), by central differences of ``params_of``."""
    theta = np.asarray(theta, float)
    p0 = params_of(theta)
    names = [n for n in names if isinstance(p0.get(n), (int, float)) and not isinstance(p0.get(n), bool)]
    D = np.zeros((len(names), len(theta)))
    for i, up, dn, h in _central_steps(theta):
        pu, pd = params_of(up), params_of(dn)
        D[:, i] = [(float(pu[n]) - float(pd[n])) / (2 * h) for n in names]
    C = D @ cov @ D.T
    return {n: float(math.sqrt(max(0.0, C[a, a]))) for a, n in enumerate(names) if math.isfinite(C[a, a])}


def forward_covariance(resid, theta0: np.ndarray, n_eff_of) -> np.ndarray | None:
    """(1) on a forward-simulation error: ``resid(θ) -> e`` (n,) [rad] the fit part's error,
    ``n_eff_of(e)`` its effective sample size. The Jacobian by central differences (``2k`` calls)."""
    theta0 = np.asarray(theta0, float)
    e0 = resid(theta0)
    J = np.zeros((len(e0), len(theta0)))
    for i, up, dn, h in _central_steps(theta0):
        eu, ed = resid(up), resid(dn)
        if len(eu) != len(e0) or len(ed) != len(e0):
            return None
        J[:, i] = (eu - ed) / (2 * h)
    return inflated_covariance(J, e0, n_eff_of(e0))
