"""The performance index that chooses the finger set (spec §3.4, T-RO 2013 eqs. 4, 5, 14-16).

    PI  = α W_A + β W_q                                                          (14)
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
"""

from __future__ import annotations

import numpy as np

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
