"""Rigid transforms of the rig: 4 x 4 homogeneous matrices, SI units (m, rad).

Frames (README "Running on the real robot"):

* ``table``: the planner's world, the table top is z = 0 (in simulation, MuJoCo's world);
  on the real rig it is defined by the ChArUco board lying on the table;
* ``base``: the arm's base frame, in which the arm takes and reports poses (Kortex);
* ``camera``: the depth camera's optical frame (OpenCV: x right, y down, z forward);
* ``hand``: the hand body's frame (palm centre; x along the fingers, z out of the back).

``T_a_b`` maps coordinates in frame ``b`` to frame ``a`` (``p_a = T_a_b @ p_b``).
Kortex gives orientations as extrinsic x-y-z Euler angles in degrees,
``R = Rz(theta_z) Ry(theta_y) Rx(theta_x)``, which :func:`euler_xyz_deg` and
:func:`from_euler_xyz_deg` convert.
"""
from __future__ import annotations

import numpy as np

from dyngrasp.sim import geometry
from dyngrasp.sim.geometry import euler_zyx_to_mat, mat_to_euler_zyx

# the rotations about the axes are the simulator's (sim.geometry), also under these names here
rot_x, rot_y, rot_z = geometry.rot_x, geometry.rot_y, geometry.rot_z


def make(R=None, p=None) -> np.ndarray:
    """The 4 x 4 transform of rotation ``R`` (3 x 3) and translation ``p`` (3,)."""
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = np.asarray(R, float)
    if p is not None:
        T[:3, 3] = np.asarray(p, float)
    return T


def check(T, name: str = "transform") -> np.ndarray:
    """``T`` as a float (4, 4) rigid transform; ValueError otherwise."""
    T = np.asarray(T, float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError(f"{name} must be a finite 4 x 4 matrix, got shape {T.shape}")
    R = T[:3, :3]
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0 or \
            not np.allclose(T[3], [0, 0, 0, 1]):
        raise ValueError(f"{name} is not a rigid transform (rotation not orthonormal or last row not 0 0 0 1)")
    return T


def inv(T) -> np.ndarray:
    T = np.asarray(T, float)
    R, p = T[:3, :3], T[:3, 3]
    return make(R.T, -R.T @ p)


def apply(T, points) -> np.ndarray:
    """Transform points (..., 3)."""
    T = np.asarray(T, float)
    return np.asarray(points, float) @ T[:3, :3].T + T[:3, 3]


def from_euler_xyz_deg(x, y, z, theta_x, theta_y, theta_z) -> np.ndarray:
    """A Kortex pose (m, degrees) as a transform."""
    R = euler_zyx_to_mat(np.deg2rad(theta_z), np.deg2rad(theta_y), np.deg2rad(theta_x))
    return make(R, [x, y, z])


def euler_xyz_deg(T) -> tuple[float, float, float, float, float, float]:
    """``(x, y, z, theta_x, theta_y, theta_z)`` of a transform (m, degrees), Kortex's convention."""
    tz, ty, tx = mat_to_euler_zyx(np.asarray(T, float)[:3, :3])  # gimbal lock: the whole rotation about z
    p = np.asarray(T, float)[:3, 3]
    return (float(p[0]), float(p[1]), float(p[2]), float(np.rad2deg(tx)), float(np.rad2deg(ty)),
            float(np.rad2deg(tz)))


def axis_angle(axis, angle: float) -> np.ndarray:
    """Rotation matrix of ``angle`` rad about ``axis`` (Rodrigues)."""
    k = np.asarray(axis, float)
    n = np.linalg.norm(k)
    if n == 0:
        return np.eye(3)
    k = k / n
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def rotation_angle(R) -> float:
    """Angle (rad) of a rotation matrix."""
    return float(np.arccos(np.clip((np.trace(np.asarray(R, float)) - 1) / 2, -1.0, 1.0)))


def error(T_a, T_b) -> tuple[float, float]:
    """(translation m, rotation rad) between two transforms."""
    D = inv(T_a) @ np.asarray(T_b, float)
    return float(np.linalg.norm(T_a[:3, 3] - T_b[:3, 3])), rotation_angle(D[:3, :3])


def perturb(T, translation_m: float, rotation_rad: float, rng: np.random.Generator) -> np.ndarray:
    """``T`` moved by exactly ``translation_m`` along a random direction and turned by exactly
    ``rotation_rad`` about a random axis through its origin (a calibration error of that size)."""
    d = rng.normal(size=3)
    a = rng.normal(size=3)
    T = np.asarray(T, float)
    out = T.copy()
    out[:3, :3] = axis_angle(a, rotation_rad) @ T[:3, :3]
    out[:3, 3] = T[:3, 3] + translation_m * d / np.linalg.norm(d)
    return out


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """``T_table_camera`` of an OpenCV camera at ``eye`` looking at ``target`` (image up ~ ``up``)."""
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, float))
    if np.linalg.norm(x) < 1e-9:  # looking straight down: image x along table +x
        x = np.array([1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return make(np.stack([x, y, z], axis=1), eye)
