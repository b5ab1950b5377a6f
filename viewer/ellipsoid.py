"""The tool's translational manipulability ellipsoid through the closed chain (T-RO 2013 eqs. 12, 23).

With the closure ``D_tool v_tool = J_CF q̇`` and ``J_CF`` (3n×3n) invertible, the finger joint
speeds ``‖q̇‖ ≤ 1`` [rad/s] reach the tool twists ``v_toolᵀ A v_tool ≤ 1`` with

    A = D_toolᵀ (J_CF J_CFᵀ)⁻¹ D_tool                        ((6+k)×(6+k))

Its shadow on the translational velocity ``ṗ_tool`` (the first three rows of ``v_tool``) is the
ellipsoid ``ṗᵀ Σ⁻¹ ṗ ≤ 1`` with ``Σ = (A⁻¹)[:3, :3]``; its semi-axes are the eigenvectors of Σ and
its radii ``√λ(Σ)`` [m/s per rad/s] — the tool-position speeds the fingers can produce.
"""

from __future__ import annotations

import numpy as np

from hiro.errors import HiroInputError


def manipulability_ellipsoid(D_tool: np.ndarray, J_CF: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(radii (3,), R (3, 3))``: radii [m/s per rad/s] and axes (columns of R, a rotation) of the
    translational manipulability ellipsoid, in the frame of ``D_tool``'s rows (Σ_b).

    ``D_tool`` (3n×(6+k)), ``J_CF`` (3n×3n). Raises :class:`HiroInputError` when the chain is
    singular (``A`` or ``J_CF`` not invertible), e.g. fewer than three non-collinear contacts.
    """
    D = np.asarray(D_tool, float)
    J = np.asarray(J_CF, float)
    if D.shape[0] != J.shape[0] or J.shape[0] != J.shape[1]:
        raise HiroInputError(f"manipulability: D_tool {D.shape} and J_CF {J.shape} do not match")
    try:
        A = D.T @ np.linalg.solve(J @ J.T, D)
        S = np.linalg.inv(A)[:3, :3]
    except np.linalg.LinAlgError:
        raise HiroInputError("manipulability: the closed chain is singular here (no ellipsoid)") from None
    S = 0.5 * (S + S.T)
    lam, V = np.linalg.eigh(S)
    if not np.all(np.isfinite(lam)) or lam.min() <= 0:
        raise HiroInputError("manipulability: the closed chain is singular here (no ellipsoid)")
    if np.linalg.det(V) < 0:
        V[:, 0] = -V[:, 0]
    return np.sqrt(lam), V
