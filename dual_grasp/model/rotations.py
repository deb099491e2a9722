"""Rotation helpers shared by controller, simulator and analysis: quaternions and pose distances.

Quaternions here are scalar first, [η, εx, εy, εz] (the paper's Q_cd, eqs 31-32), unless a name says
``xyzw`` (ROS and scipy order). numpy only.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation


def quat_from_matrix(R: np.ndarray) -> np.ndarray:
    """Unit quaternions [η, εx, εy, εz] of rotation matrices (..., 3, 3) -> (..., 4)."""
    xyzw = Rotation.from_matrix(np.asarray(R, dtype=float).reshape(-1, 3, 3)).as_quat()
    return np.concatenate([xyzw[:, 3:], xyzw[:, :3]], axis=1).reshape(np.shape(R)[:-2] + (4,))


def matrix_from_quat(q: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) of a unit quaternion [η, εx, εy, εz] (closed form: no scipy object per call)."""
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def continuous_quats(q: np.ndarray) -> np.ndarray:
    """A copy of quaternions (n, 4) with signs flipped so that neighbours lie in one hemisphere.

    Either sign order works (scalar first or last): q and −q are the same rotation, and interpolation
    or differentiation needs one continuous branch.
    """
    q = np.array(q, dtype=float)
    for i in range(1, len(q)):
        if q[i] @ q[i - 1] < 0.0:
            q[i] = -q[i]
    return q


def pose_distance(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Translation (m) and rotation angle (rad) between poses A and B, (..., 4, 4) each -> (...), (...)."""
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    dR = np.einsum("...ji,...jk->...ik", A[..., :3, :3], B[..., :3, :3])
    angle = np.arccos(np.clip(0.5 * (np.trace(dR, axis1=-2, axis2=-1) - 1.0), -1.0, 1.0))
    return np.linalg.norm(B[..., :3, 3] - A[..., :3, 3], axis=-1), angle
