"""The two dense linear-algebra steps the modal analysis needs, on numpy alone.

scipy.linalg's package import costs 0.2 s (it clones numpy for its array API layer),
which `dualhoist identify` paid only for a 2x6 null space and a 4x4 generalized
eigenproblem. Both are a few lines on numpy's LAPACK (the same routines: gesdd, potrf,
syevd). Eigenvectors are given a sign convention (largest component positive) so a
displaced-mode start is the same on every LAPACK build.
"""

from __future__ import annotations

import numpy as np


def null_space(a: np.ndarray) -> np.ndarray:
    """Orthonormal basis (columns) of {x : a x = 0}, by SVD, rank at eps * max(shape)."""
    _, s, vh = np.linalg.svd(a, full_matrices=True)
    tol = (s.max() if s.size else 0.0) * np.finfo(float).eps * max(a.shape)
    rank = int(np.sum(s > tol))
    return vh[rank:].T.copy()


def eigh_general(k: np.ndarray, m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """K v = w M v for symmetric K and positive-definite M: ascending w, and V with
    V^T M V = I, each column signed so its largest-magnitude entry is positive."""
    low = np.linalg.cholesky(0.5 * (m + m.T))  # M = L L^T
    low_inv = np.linalg.inv(low)
    c = low_inv @ (0.5 * (k + k.T)) @ low_inv.T
    w, y = np.linalg.eigh(0.5 * (c + c.T))
    v = low_inv.T @ y
    return w, signed_columns(v)


def signed_columns(v: np.ndarray) -> np.ndarray:
    """Each column times the sign of its largest-magnitude entry (first on a tie)."""
    big = v[np.argmax(np.abs(v), axis=0), np.arange(v.shape[1])]
    return v * np.where(big < 0, -1.0, 1.0)
