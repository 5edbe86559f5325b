"""Rotations: matrices, quaternions (MuJoCo's w, x, y, z order) and the conversions between them.

Two quaternion conversions exist on purpose: :func:`mat_to_quat` / :func:`quat_to_mat` are MuJoCo's
(``mju_mat2Quat`` / ``mju_quat2Mat``), used for poses given to the simulator;
:func:`mat_to_quat_trimesh` / :func:`quat_to_mat_trimesh` are trimesh's (an eigenvector method),
used for the collision geoms of object models. Both give the same rotation, but not the same
last bits, so each caller keeps the one its results were made with.
"""
from __future__ import annotations

import mujoco
import numpy as np
import trimesh


def rot_x(a) -> np.ndarray:
    """Rotation matrix of ``a`` rad about x."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a) -> np.ndarray:
    """Rotation matrix of ``a`` rad about y."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(a) -> np.ndarray:
    """Rotation matrix of ``a`` rad about z."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def euler_zyx_to_mat(z, y, x) -> np.ndarray:
    """``Rz(z) @ Ry(y) @ Rx(x)`` (extrinsic x, then y, then z; angles in rad)."""
    return rot_z(z) @ rot_y(y) @ rot_x(x)


def euler_zyx_to_mats(z, y, x) -> np.ndarray:
    """Batched ``Rz(z) Ry(y) Rx(x)``: (..., 3, 3) for angle arrays (...), the product written
    out entry by entry (not the same last bits as :func:`euler_zyx_to_mat`'s matrix products)."""
    x, y, z = (np.asarray(a, float) for a in (x, y, z))
    cx, sx, cy, sy, cz, sz = np.cos(x), np.sin(x), np.cos(y), np.sin(y), np.cos(z), np.sin(z)
    R = np.empty(x.shape + (3, 3))
    R[..., 0, 0] = cz * cy
    R[..., 0, 1] = cz * sy * sx - sz * cx
    R[..., 0, 2] = cz * sy * cx + sz * sx
    R[..., 1, 0] = sz * cy
    R[..., 1, 1] = sz * sy * sx + cz * cx
    R[..., 1, 2] = sz * sy * cx - cz * sx
    R[..., 2, 0] = -sy
    R[..., 2, 1] = cy * sx
    R[..., 2, 2] = cy * cx
    return R


def mat_to_euler_zyx(R) -> tuple[float, float, float]:
    """``(z, y, x)`` [rad] with ``R = Rz(z) Ry(y) Rx(x)``, y in [-pi/2, pi/2]; at gimbal lock
    (``|R[2, 0]| = 1``) the whole rotation about z goes into ``z`` and ``x = 0``."""
    R = np.asarray(R, float)
    y = float(np.arcsin(np.clip(-R[2, 0], -1.0, 1.0)))
    if abs(R[2, 0]) < 1.0 - 1e-9:
        z = float(np.arctan2(R[1, 0], R[0, 0]))
        x = float(np.arctan2(R[2, 1], R[2, 2]))
    else:  # gimbal lock
        z = float(np.arctan2(-R[0, 1], R[1, 1]))
        x = 0.0
    return z, y, x


def yaw_quat(theta: float) -> np.ndarray:
    """The quaternion (w, x, y, z) of a rotation of ``theta`` rad about z."""
    return np.array([np.cos(theta / 2), 0.0, 0.0, np.sin(theta / 2)])


def mat_to_quat(R: np.ndarray) -> np.ndarray:
    """The unit quaternion (w, x, y, z) of rotation matrix ``R`` (MuJoCo's ``mju_mat2Quat``)."""
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    return q


def quat_to_mat(q) -> np.ndarray:
    """The rotation matrix (3, 3) of unit quaternion ``q`` (w, x, y, z) (MuJoCo's ``mju_quat2Mat``)."""
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(q, float))
    return R.reshape(3, 3)


def mat_to_quat_trimesh(R: np.ndarray) -> np.ndarray:
    """The quaternion (w, x, y, z) of rotation matrix ``R`` (3, 3) by trimesh's
    ``quaternion_from_matrix`` (the object models' geoms)."""
    q = trimesh.transformations.quaternion_from_matrix(np.vstack([np.hstack([R, np.zeros((3, 1))]),
                                                                  [0, 0, 0, 1]]))
    return np.asarray(q, dtype=float)  # (w, x, y, z), as MuJoCo


def quat_to_mat_trimesh(q) -> np.ndarray:
    """The rotation matrix (3, 3) of quaternion ``q`` (w, x, y, z) by trimesh's ``quaternion_matrix``."""
    return trimesh.transformations.quaternion_matrix(q)[:3, :3]


def rotation_between(axis_from, axis_to) -> np.ndarray:
    """The 4 x 4 homogeneous rotation (trimesh's) turning direction ``axis_from`` onto ``axis_to``
    about their common normal (a half turn about a perpendicular axis when they are opposite)."""
    T = np.eye(4)
    a = np.asarray(axis_from, float) / np.linalg.norm(axis_from)
    b = np.asarray(axis_to, float) / np.linalg.norm(axis_to)
    v = np.cross(a, b)
    c = float(a @ b)
    if np.linalg.norm(v) < 1e-12:
        if c > 0:
            return T
        perp = np.array([1.0, 0, 0]) if abs(a[0]) < 0.9 else np.array([0, 1.0, 0])
        return trimesh.transformations.rotation_matrix(np.pi, np.cross(a, perp))
    return trimesh.transformations.rotation_matrix(np.arccos(np.clip(c, -1, 1)), v)


def quat_z_to(direction) -> np.ndarray:
    """MuJoCo quaternion (w, x, y, z) turning a geom's local z axis onto ``direction``."""
    return np.asarray(trimesh.transformations.quaternion_from_matrix(rotation_between([0, 0, 1], direction)), float)
