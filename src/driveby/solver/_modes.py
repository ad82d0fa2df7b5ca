"""The bridge's modes for the modal kernels: an exact change of coordinates where the
bridge's damping is classical (`modal_basis`), and the largest bridge it is used for."""

from __future__ import annotations

import numpy as np

__all__ = ["MODAL_LIMIT", "modal_basis"]


#: Largest bridge (DOFs) integrated in modal coordinates: the dense modes cost
#: O(n_dof^2) memory and O(n_dof^3) once to compute.
MODAL_LIMIT = 600


def modal_basis(system) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """The bridge's modes for the modal batch kernel, or None where it does not apply.

    Returns (Phi, d, c, Phi^T M_b): the modes of (A_b, M_b) as columns (all of them:
    an exact change of coordinates), diag(Phi^T A_b Phi), diag(Phi^T C_b Phi), and the
    map of physical bridge DOFs to modal coordinates. None for a rigid bridge, more than
    ``MODAL_LIMIT`` bridge DOFs, or a damping the modes do not diagonalise (off-diagonal
    Phi^T C_b Phi above 1e-10 of its diagonal).
    """
    from scipy.linalg import eigh

    s = system.matrices
    nb = system.n_bridge_dof
    if nb == 0 or nb > MODAL_LIMIT:
        return None

    def dense(band: np.ndarray, symmetric: bool) -> np.ndarray:
        out = np.zeros((nb, nb))
        for d in range(band.shape[0]):
            idx = np.arange(nb - d)
            out[idx + d, idx] = band[d, :nb - d]
            if symmetric and d:
                out[idx, idx + d] = band[d, :nb - d]
        return out

    lower = dense(s.chol, symmetric=False)
    a_b = lower @ lower.T
    m_b, c_b = dense(s.mband, True), dense(s.cband, True)
    lam, phi = eigh(a_b, m_b)
    cm = phi.T @ c_b @ phi
    diag = np.diag(cm).copy()
    off = cm - np.diag(diag)
    if np.any(c_b) and np.max(np.abs(off)) > 1e-10 * max(np.max(np.abs(diag)), 1e-300):
        return None
    if not np.any(c_b):
        diag[:] = 0.0
    return (np.ascontiguousarray(phi), lam, diag, np.ascontiguousarray(phi.T @ m_b))
