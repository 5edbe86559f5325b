"""The grasp action convention: ``u = (x, y, z, psi, theta, phi, q)``, the hand's reference
point and orientation, and the paper's sampling space.

* **Hand reference point**: the site ``grasp_center`` of the hand (:func:`dyngrasp.sim.hand.grasp_center_local`),
  fixed in the hand frame; the action places it at ``centroid + (x, y, z)`` (world axes, m; the
  centroid is the *perceived* one).
* **Orientation**: ``R = Rz(phi - pi/2) @ Ry(theta) @ Rx(psi)`` (hand frame: x along the fingers,
  y along the knuckle line toward the thumb, z out of the back of the hand).
* ``q`` in [0, 1] is the gesture's generalised DoF (paper Table 1).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dyngrasp.sim import hand
from dyngrasp.sim.geometry import euler_zyx_to_mat, mat_to_quat
from dyngrasp.infra.checks import config_range


GRASP_CENTER_LOCAL = hand.grasp_center_local()  # the site grasp_center of hand.xml


ACTION_NAMES = ("x", "y", "z", "psi", "theta", "phi", "q")


def hand_orientation(psi: float, theta: float, phi: float) -> np.ndarray:
    """World rotation matrix of the hand: ``Rz(phi - pi/2) @ Ry(theta) @ Rx(psi)``.

    ``phi`` is the yaw of the hand's knuckle line (its +y axis, toward the thumb): at
    ``phi = phi0`` the knuckle line lies along the object's long axis and the fingers close
    across it, which is what "aligned with phi0" means for a wrap. ``theta`` pitches about the
    knuckle line (positive: fingertips down), ``psi`` rolls about the finger direction.
    """
    return euler_zyx_to_mat(phi - np.pi / 2, theta, psi)


def wrist_pose(centroid, action) -> tuple[np.ndarray, np.ndarray]:
    """World position and quaternion of the hand body for a grasp action about ``centroid``."""
    x, y, z, psi, theta, phi = (float(a) for a in action[:6])
    R = hand_orientation(psi, theta, phi)
    target = np.asarray(centroid, float) + np.array([x, y, z])
    return target - R @ GRASP_CENTER_LOCAL, mat_to_quat(R)


def check_action(action) -> np.ndarray:
    a = np.asarray(action, float)
    if a.shape != (7,):
        raise ValueError(f"a grasp action has 7 values {ACTION_NAMES}, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"grasp action has non-finite values: {a}")
    if not 0.0 <= a[6] <= 1.0:
        raise ValueError(f"gesture DoF q must be in [0, 1], got {a[6]}")
    return a


@dataclass
class ActionSpace:
    """The paper's sampling space of grasp actions (SI: m and rad; the paper gives cm)."""

    x: tuple = (-0.03, 0.03)
    y: tuple = (-0.03, 0.03)
    z: tuple = (-0.03, 0.03)
    psi: tuple = (-0.2, 0.2)
    theta: tuple = (-0.1, 0.6)
    dphi: tuple = (-1.57, 1.57)  # phi = phi0 + dphi
    q: tuple = (0.2, 1.0)

    def __post_init__(self):
        for k in ("x", "y", "z", "psi", "theta", "dphi"):
            setattr(self, k, config_range(f"action space {k}", getattr(self, k)))
        self.q = config_range("action space q", self.q, 0.0, 1.0)

    def sample(self, rng: np.random.Generator, phi0: float, n: int | None = None) -> np.ndarray:
        """Uniform samples, shape (7,) or (n, 7): (x, y, z, psi, theta, phi, q)."""
        size = None if n is None else (n,)
        cols = [rng.uniform(*getattr(self, k), size=size) for k in ("x", "y", "z", "psi", "theta", "dphi", "q")]
        cols[5] = cols[5] + phi0
        return np.stack(cols, axis=-1)
