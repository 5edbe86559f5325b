"""Rotations: matrices, quaternions (MuJoCo's w, x, y, z order) and the conversions between them."""
from __future__ import annotations

import mujoco
import numpy as np


def mat_to_quat(R: np.ndarray) -> np.ndarray:
    """The unit quaternion (w, x, y, z) of rotation matrix ``R`` (MuJoCo's ``mju_mat2Quat``)."""
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    return q
