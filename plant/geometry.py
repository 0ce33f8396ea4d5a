"""Angles the user sees, from hook positions and body orientation (vectorized)."""

from __future__ import annotations

import numpy as np


def cable_angles(hook: np.ndarray, top: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(theta, phi): cable swing in the trolley (y-z) and bridge (x-z) planes, rad."""
    d = np.asarray(hook) - np.asarray(top)
    theta = np.arctan2(d[..., 1], -d[..., 2])
    phi = np.arctan2(d[..., 0], -d[..., 2])
    return theta, phi


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) w,x,y,z -> rotation matrices (..., 3, 3)."""
    q0, q1, q2, q3 = np.moveaxis(np.asarray(q, float), -1, 0)
    return np.stack(
        [
            np.stack(
                [1 - 2 * (q2**2 + q3**2), 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)], -1
            ),
            np.stack(
                [2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1**2 + q3**2), 2 * (q2 * q3 - q0 * q1)], -1
            ),
            np.stack(
                [2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1**2 + q2**2)], -1
            ),
        ],
        -2,
    )


def matrix_to_quat(R: np.ndarray) -> np.ndarray:
    """One rotation matrix -> unit quaternion w,x,y,z (w >= 0)."""
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(R).as_quat()
    q = np.array([w, x, y, z])
    return q if w >= 0 else -q


def payload_angles(R: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(beta pitch about x, gamma twist about z, psi roll about the hook line), rad.

    R = Rz(gamma) Rx(beta) Ry(psi) with body y the hook line.
    """
    R = np.asarray(R)
    e = R[..., :, 1]
    beta = np.arcsin(np.clip(e[..., 2], -1, 1))
    gamma = np.arctan2(-e[..., 0], e[..., 1])
    cg, sg = np.cos(gamma), np.sin(gamma)
    cb, sb = np.cos(beta), np.sin(beta)
    # first row of Rx(beta)^T Rz(gamma)^T R: Ry(psi) = [[c, 0, s], ...]
    r0 = cg[..., None] * R[..., 0, :] + sg[..., None] * R[..., 1, :]
    del cb, sb
    psi = np.arctan2(r0[..., 2], r0[..., 0])
    return beta, gamma, psi
