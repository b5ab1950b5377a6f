"""The performance index of a grasp: the connection analysis ranks finger sets by it and the arm
controller raises it (spec §3.4 and §5.1, T-RO 2013 eqs. 4, 5, 14-16, 27).

    PI  = α W̄_A + β W_q ,   W̄_A = W_A^(1/d)                                     (14), normalised
    W_q = − Σ_i Σ_j [ exp(−γ (q_ij − a_ij)) + exp(γ (q_ij − b_ij)) ]              (16)

a_ij < b_ij are the joint limits [rad], γ [1/rad] the penalty sharpness (``params/hiro3.toml``
``performance_index.gamma``); W_q ≤ 0, ≈ 0 well inside the range.

W_A (15): only "det(D_toolᵀD_tool)" survives in the seed, so five variants are computed and
reported (spec §3.4 table). All use the dimensionless maps

    D̂_tool = D_tool · diag(1, 1, 1, 1/L, 1/L, 1/L, 1/L per revolute tool joint)
    Ĵ_CF   = J_CF / L

with L = l1 + l2 the finger length [m], so that W_A and W_q can be added:

    A  sqrt(det(D̂ᵀD̂))                        grasp geometry; 0 when the contacts are collinear
    B  sqrt(det(B̂ᵀB̂)),  B̂ = Ĵ_CF⁻¹ D̂         joint motion per tool motion (eq. 4 form)
    C  1 / B                                  tool velocity per joint speed; 0 at a finger singularity
    D  sqrt(det(D̂ᵀĴĴᵀD̂)) / det(D̂ᵀD̂)          Yoshikawa measure of v = J_t q̇, J_t = D̂⁺ Ĵ_CF
    E  sqrt(det(D̂ᵀD̂)) · |det Ĵ_CF|            grasp × finger manipulability  ← default

**Default: E.** It is zero at both kinds of singularity (collinear contacts or an idle tool
motion: the first factor; any finger singular: the second), it is a product of the two
quantities the paper names ("a manipulability measure of the haptic finger" and
det(D_toolᵀD_tool)), it is finite everywhere (B and C blow up or vanish together and D divides
by the grasp determinant), and |det Ĵ_CF| = Π_i |det Ĵ_Fi| separates finger assignments even
when the contact points are fixed, which A alone cannot.

**Normalisation (W̄_A = W_A^(1/d)).** Every variant is a product of d singular values of
dimensionless maps (A, B, C, D: the 6+k singular values of D̂, B̂ or J_t; E: those of D̂ times the
3n of Ĵ_CF, d = 6+k+3n). The raw product shrinks geometrically with d (the knife's E ≈ 1e-3 with
d = 15, beside W_q ≈ −0.02), so that the joint-limit term alone would rank finger sets and drive
the arm. W̄_A = W_A^(1/d) is the geometric mean of those singular values: a typical gain of the
map, O(0.1-1) for every tool and finger count, still zero at both kinds of singularity and
monotone in W_A (it ranks grasps with the same d exactly as W_A does). W_q is left as eq. (16):
−e^(−γ m) per joint at a margin m from its limit, −1 on the limit. With γ = 15 rad⁻¹ a joint
0.1 rad from its limit costs 0.22, about a third of the knife's W̄_A ≈ 0.63: the two terms now
trade against each other. ``hiro connect`` and the arm controller use the same
:func:`performance_index`.

**Gradient for the arm (eq. 27).** With the contacts held in the world, moving the arm leaves
the tool still, so D_tool's singular values (which depend only on relative positions) do not
change; only the finger angles do, dq_Fi/dq_A = −(D_Fi J_Fi)⁻¹ J_seat_i,A. Then
∂ log W_E /∂q_A = Σ_i g_iᵀ dq_Fi/dq_A, with g_ij = ∂ log|det J_i|/∂q_ij = tr(J_i⁻¹ ∂J_i/∂q_ij)
(:func:`log_abs_det_gradient`), and ∂W̄_A = (W̄_A / d) ∂ log W_A.
"""

from __future__ import annotations

import numpy as np

from hiro.fastsolve import inv as _fast_inv

VARIANTS = ("A", "B", "C", "D", "E")
DEFAULT_VARIANT = "E"


def scale_vector(n_tool: int, revolute_tool_joints: list[bool], L: float) -> np.ndarray:
    """Column scaling of D_tool that makes it dimensionless: (6+k,)."""
    s = np.ones(n_tool)
    s[3:6] = 1.0 / L
    for i, rev in enumerate(revolute_tool_joints):
        if rev:
            s[6 + i] = 1.0 / L
    return s


def w_a_dimension(variant: str, n_tool: int, n_contacts: int) -> int:
    """d: the number of singular values whose product the W_A variant is (module docstring)."""
    return n_tool + 3 * n_contacts if variant == "E" else n_tool


def normalise_w_a(w_a, d: int):
    """W̄_A = W_A^(1/d) (module docstring); +inf stays +inf, 0 stays 0. Shape preserved."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.power(np.clip(np.asarray(w_a, float), 0.0, None), 1.0 / d)


def performance_index(w_a_bar, w_q_value, alpha: float = 1.0, beta: float = 1.0):
    """PI = α W̄_A + β W_q (eq. 14 with the normalised W̄_A of :func:`normalise_w_a`)."""
    return alpha * np.asarray(w_a_bar) + beta * np.asarray(w_q_value)


def w_q_gradient(q: np.ndarray, lower: np.ndarray, upper: np.ndarray, gamma: float) -> np.ndarray:
    """∂W_q/∂q, eq. (16): γ e^(−γ(q−a)) − γ e^(γ(q−b)) [1/rad]. Shape (n,) → (n,)."""
    return gamma * (np.exp(-gamma * (q - lower)) - np.exp(gamma * (q - upper)))


_LO = np.array([[min(j, k) for k in range(3)] for j in range(3)])
_HI = np.array([[max(j, k) for k in range(3)] for j in range(3)])
_P1, _P2 = np.array([1, 2, 0]), np.array([2, 0, 1])            # the cross product's index cycles
_LO_P1 = _LO_P2 = _LO[:, :, None]
_HI_P1 = _HI_P2 = _HI[:, :, None]
# both terms of the cross product gathered at once: index (term, j, k, m)
_LO2, _HI2 = _LO[None, :, :, None], _HI[None, :, :, None]
_PA = np.stack([_P1, _P2])[:, None, None, :]     # a's components: [1 2 0] then [2 0 1]
_PB = np.stack([_P2, _P1])[:, None, None, :]     # b's components: [2 0 1] then [1 2 0]


def log_abs_det_gradient(J_lin: np.ndarray, J_ang: np.ndarray, J_inv: np.ndarray | None = None) -> np.ndarray:
    """∂ log|det J|/∂q_j for the translational Jacobian J (3×3) of a point on a serial chain of
    three revolute joints, given J (3×3, columns ẑ_k × (p − o_k)) and the angular Jacobian J_ang
    (3×3, columns the joint axes ẑ_k), in one frame fixed to the chain's base.

    For a serial chain ∂J_k/∂q_j = ẑ_min(j,k) × J_max(j,k) (the column of the later joint
    rotates about the earlier axis), and ∂ log|det J| = tr(J⁻¹ ∂J). Returns (3,) [1/rad].
    Batched: J_lin, J_ang of shape (..., 3, 3) give (..., 3). ``J_inv``: J⁻¹ if the caller has it.
    """
    J = np.asarray(J_lin, float)
    Z = np.asarray(J_ang, float)
    Jinv = _fast_inv(J) if J_inv is None else J_inv     # np.linalg.inv, bit for bit
    Zt, Jt = np.swapaxes(Z, -1, -2), np.swapaxes(J, -1, -2)   # (..., k, 3): columns as rows
    # a × b = a[1 2 0] b[2 0 1] − a[2 0 1] b[1 2 0], a = ẑ_min(j,k), b = J_max(j,k), each factor
    # gathered for both terms at once: (..., term, j, k, m)
    A, B = Zt[..., _LO2, _PA], Jt[..., _HI2, _PB]
    AB = A * B
    dJ = AB[..., 0, :, :, :] - AB[..., 1, :, :, :]
    # (..., j, k, m) = ∂J[m,k]/∂q_j
    # tr(J⁻¹ ∂J_j) = Σ_k Σ_m Jinv[k, m] ∂J[m, k]: one product over (k, m)
    lead = dJ.shape[:-3]
    return (dJ.reshape(*lead, 3, 9) @ Jinv.reshape(*lead, 9, 1))[..., 0]


def w_q(q: np.ndarray, lower: np.ndarray, upper: np.ndarray, gamma: float) -> np.ndarray:
    """W_q, eq. (16), summed over the last axis. Shapes (..., n) → (...)."""
    return -np.sum(np.exp(-gamma * (q - lower)) + np.exp(gamma * (q - upper)), axis=-1)


def _sqrt_det_gram(M: np.ndarray) -> np.ndarray:
    """sqrt(det(MᵀM)) for a stack (..., r, c), r ≥ c, via the singular values (stable)."""
    s = np.linalg.svd(M, compute_uv=False)
    return np.prod(s, axis=-1)


def w_a_all(D_hat: np.ndarray, J_blocks: np.ndarray) -> dict[str, np.ndarray]:
    """All W_A variants for a stack of poses.

    D_hat: (P, 3n, 6+k) dimensionless D̂_tool; J_blocks: (P, n, 3, 3) the Ĵ_Fi blocks.
    Returns variant → (P,) values; B is +inf where a finger is singular.
    """
    P, rows, cols = D_hat.shape
    n = J_blocks.shape[1]
    grasp = _sqrt_det_gram(D_hat)
    detJ = np.prod(np.abs(np.linalg.det(J_blocks)), axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.linalg.inv(np.where(detJ[:, None, None, None] > 0, J_blocks, np.eye(3)))
        Bh = np.matmul(inv, D_hat.reshape(P, n, 3, cols)).reshape(P, rows, cols)
        wb = np.where(detJ > 0, _sqrt_det_gram(Bh), np.inf)
        wc = np.where(np.isfinite(wb) & (wb > 0), 1.0 / wb, 0.0)
        # Ĵ_CFᵀ D̂ block by block: row block i is Ĵ_Fiᵀ D̂_i
        K = np.matmul(np.swapaxes(J_blocks, -1, -2), D_hat.reshape(P, n, 3, cols)).reshape(P, rows, cols)
        G = np.matmul(np.swapaxes(D_hat, -1, -2), D_hat)
        H = np.matmul(np.swapaxes(K, -1, -2), K)
        dG = np.linalg.det(G)
        wd = np.where(dG > 0, np.sqrt(np.clip(np.linalg.det(H), 0, None)) / np.where(dG > 0, dG, 1), 0.0)
    return {"A": grasp, "B": wb, "C": wc, "D": wd, "E": grasp * detJ}


def conditioning(D_hat: np.ndarray, J_blocks: np.ndarray) -> dict[str, np.ndarray]:
    """σ_min of D̂_tool (distance of the grasp to singularity), the smallest finger σ_min, and the
    condition number of the closed-chain map B̂ = Ĵ_CF⁻¹ D̂_tool (∞ at either singularity)."""
    P, rows, cols = D_hat.shape
    n = J_blocks.shape[1]
    sD = np.linalg.svd(D_hat, compute_uv=False)
    sJ = np.linalg.svd(J_blocks, compute_uv=False)  # (P, n, 3)
    sig_f = sJ[..., -1].min(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ok = sig_f > 0
        inv = np.linalg.inv(np.where(ok[:, None, None, None], J_blocks, np.eye(3)))
        Bh = np.matmul(inv, D_hat.reshape(P, n, 3, cols)).reshape(P, rows, cols)
        sB = np.linalg.svd(Bh, compute_uv=False)
        cond = np.where(ok & (sB[:, -1] > 0), sB[:, 0] / sB[:, -1], np.inf)
    return {"sigma_min_D_tool": sD[:, -1], "sigma_min_D_rel": sD[:, -1] / sD[:, 0],
            "sigma_min_finger": sig_f, "cond": cond}
