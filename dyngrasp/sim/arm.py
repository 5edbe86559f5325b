"""The arm that carries the hand: a compliant, force-limited 6-DoF wrist with the Kinova Gen3's limits.

The hand is mounted on six arm joints added to its root body by :func:`add_arm` (MjSpec):
three slides ``arm_x, arm_y, arm_z`` along the world axes, then three hinges ``arm_yaw`` (world
z), ``arm_pitch`` (the yawed y axis) and ``arm_roll`` (the pitched x axis), so that the hand's
world orientation is ``Rz(yaw) @ Ry(pitch) @ Rx(roll)``, which is exactly
:func:`dyngrasp.sim.episode.cpu.hand_orientation` with ``yaw = phi - pi/2``. The slide coordinates are the
world position of the hand frame's origin (the palm centre) in metres.

Each arm joint is driven by a position servo with a stiffness and a damping (a Cartesian
impedance controller) whose force is *saturated* at what a Kinova Gen3 can push: the commanded
pose is tracked while the hand moves freely, and a hand pressed against the table yields
instead of pushing with hundreds of newtons. Values and their references are in
``assets/hand/README.md`` (section "Arm"); every one is a field of :class:`ArmConfig`.

Motion is planned as straight Cartesian segments with a minimum-jerk time law whose duration
respects the arm's speed and acceleration limits (:func:`segment_duration`). The servo target is
fed forward by ``kv / kp`` times the commanded velocity so that a moving hand does not lag
behind its trajectory. SI units throughout.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from dyngrasp.sim import hand
from dyngrasp.sim.geometry import mat_to_euler_zyx, quat_to_mat

ARM_JOINTS: tuple[str, ...] = ("arm_x", "arm_y", "arm_z", "arm_yaw", "arm_pitch", "arm_roll")
"""Arm joint names; each has a position actuator of the same name."""
SLIDES = ARM_JOINTS[:3]
HINGES = ARM_JOINTS[3:]

# the peak speed and acceleration of a minimum-jerk segment of length D and duration T
_MJ_PEAK_SPEED = 1.875  # x D / T
_MJ_PEAK_ACCEL = 5.7735  # x D / T^2


@dataclass(frozen=True)
class ArmConfig:
    """Limits and impedance of the arm at the wrist (SI units).

    Datasheet values are those of the Kinova Gen3 (User Guide, "Normal use definition" and
    specifications): 4 kg continuous payload at mid range, 50 cm/s maximum Cartesian translation
    speed. The rest are controller settings of ours, chosen inside those limits; see the
    hand README for the reasoning behind each.
    """

    force_limit: float = 39.2  # N per axis: 4 kg payload x g (Gen3 mid-range continuous)
    torque_limit: float = 3.9  # N m per axis: that payload 10 cm from the wrist
    translational_stiffness: float = 2000.0  # N/m (impedance controller)
    rotational_stiffness: float = 60.0  # N m/rad
    damping_ratio: float = 1.0  # critically damped
    apparent_mass: float = 1.0  # kg, the arm's end-effector inertia added on each slide
    apparent_inertia: float = 0.005  # kg m^2, likewise on each wrist hinge
    max_speed: float = 0.5  # m/s, Gen3 maximum Cartesian translation speed
    max_accel: float = 2.0  # m/s^2, our trajectory limit
    max_angular_speed: float = 1.0  # rad/s, our trajectory limit
    guard_force: float = 8.0  # N: the guarded descent stops when the wrist force exceeds it

    def __post_init__(self):
        for k in ("force_limit", "torque_limit", "translational_stiffness", "rotational_stiffness",
                  "damping_ratio", "apparent_mass", "apparent_inertia", "max_speed", "max_accel",
                  "max_angular_speed", "guard_force"):
            v = getattr(self, k)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"arm {k} must be positive and finite, got {v!r}")
        if self.guard_force >= self.force_limit:
            raise ValueError(f"arm guard_force {self.guard_force} N must be below the force limit "
                             f"{self.force_limit} N (the arm could not feel it)")


DEFAULT_ARM = ArmConfig()


def add_arm(spec: mujoco.MjSpec, park_pos, cfg: ArmConfig = DEFAULT_ARM) -> None:
    """Mount the hand body ``hand`` of ``spec`` on the six arm joints, parked at ``park_pos``.

    The slides' reference positions are ``park_pos``, so ``qpos`` of a slide is the world
    coordinate of the palm centre and ``qpos0`` is the parked pose.
    """
    body = spec.body("hand")
    if body is None:
        raise ValueError("the spec has no body 'hand'")
    if len(body.joints):
        raise ValueError("the hand body already has joints; add_arm mounts a fixed-base hand")
    park = np.asarray(park_pos, float)
    m_hand = hand.hand_mass()
    body.pos = park
    body.quat = [1.0, 0.0, 0.0, 0.0]
    m_t = cfg.apparent_mass + m_hand
    kv_t = 2.0 * cfg.damping_ratio * np.sqrt(cfg.translational_stiffness * m_t)
    kv_r = 2.0 * cfg.damping_ratio * np.sqrt(cfg.rotational_stiffness * (cfg.apparent_inertia + 1e-3))
    axes = {"arm_x": (1, 0, 0), "arm_y": (0, 1, 0), "arm_z": (0, 0, 1),
            "arm_yaw": (0, 0, 1), "arm_pitch": (0, 1, 0), "arm_roll": (1, 0, 0)}
    for k, name in enumerate(ARM_JOINTS):
        slide = name in SLIDES
        j = body.add_joint(name=name, axis=axes[name],
                           type=mujoco.mjtJoint.mjJNT_SLIDE if slide else mujoco.mjtJoint.mjJNT_HINGE,
                           armature=cfg.apparent_mass if slide else cfg.apparent_inertia,
                           damping=0.0, limited=mujoco.mjtLimited.mjLIMITED_FALSE)
        j.ref = float(park[k]) if slide else 0.0
        kp = cfg.translational_stiffness if slide else cfg.rotational_stiffness
        kv = kv_t if slide else kv_r
        lim = cfg.force_limit if slide else cfg.torque_limit
        act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=kp, kv=kv)
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-lim, lim]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE


def joint_values(pos, quat) -> np.ndarray:
    """Arm joint values ``(x, y, z, yaw, pitch, roll)`` of a hand pose (pos m, quat w x y z)."""
    R = quat_to_mat(np.asarray(quat, float) / np.linalg.norm(quat))
    yaw, pitch, roll = mat_to_euler_zyx(R)  # R = Rz(yaw) Ry(pitch) Rx(roll); gimbal lock: all in yaw
    p = np.asarray(pos, float)
    return np.array([p[0], p[1], p[2], yaw, pitch, roll])


class Arm:
    """Read and command the arm of a compiled scene by joint and actuator names."""

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self.qadr = np.array([model.jnt_qposadr[model.joint(j).id] for j in ARM_JOINTS])
        self.vadr = np.array([model.jnt_dofadr[model.joint(j).id] for j in ARM_JOINTS])
        self.act = np.array([model.actuator(j).id for j in ARM_JOINTS])
        self.kp = model.actuator_gainprm[self.act, 0].copy()
        self.kv = -model.actuator_biasprm[self.act, 2].copy()
        self.force_limit = model.actuator_forcerange[self.act, 1].copy()
        self.feed_forward = self.kv / self.kp  # target offset per unit target velocity [s]
        self.z = SLIDES.index("arm_z")
        self.wrist_act = self.act[:3]

    def command(self, data: mujoco.MjData, q_target, qd_target=None) -> None:
        """Servo targets for joint values ``q_target`` moving at ``qd_target`` (feed-forward)."""
        ctrl = np.asarray(q_target, float)
        if qd_target is not None:
            ctrl = ctrl + self.feed_forward * np.asarray(qd_target, float)
        data.ctrl[self.act] = ctrl

    def teleport(self, data: mujoco.MjData, q) -> None:
        """Put the arm at joint values ``q`` at rest and hold it there."""
        data.qpos[self.qadr] = q
        data.qvel[self.vadr] = 0.0
        self.command(data, q)

    def q(self, data: mujoco.MjData) -> np.ndarray:
        return data.qpos[self.qadr].copy()

    def wrist_force(self, data: mujoco.MjData) -> np.ndarray:
        """Force (N) the three slide servos exert on the hand, world axes."""
        return data.actuator_force[self.wrist_act]

    def wrist_force_norm(self, data: mujoco.MjData) -> float:
        """``np.linalg.norm(wrist_force(data))`` (the same number: the root of the dot product), cheaper."""
        f = data.actuator_force[self.wrist_act]
        return math.sqrt(float(f.dot(f)))

    def press(self, data: mujoco.MjData, q_hold, force: float) -> None:
        """Hold the pose ``q_hold`` but push down with ``force`` (N) only: the z servo's target
        rides ``force / kp`` below the hand, so the hand yields upward to anything pushing harder
        (the guarded descent's contact phase)."""
        q = np.array(q_hold, float)
        z = self.z
        q[z] = data.qpos[self.qadr[z]] - force / self.kp[z]
        self.command(data, q)

    def hold(self, data: mujoco.MjData) -> None:
        """Stop where the hand is now: command the current pose at zero velocity."""
        self.command(data, self.q(data))


def segment_duration(distance: float, cfg: ArmConfig = DEFAULT_ARM, angle: float = 0.0,
                     minimum: float = 0.05) -> float:
    """Shortest minimum-jerk duration (s) of a straight segment of ``distance`` m (and a
    rotation of ``angle`` rad) within the speed and acceleration limits."""
    d, a = abs(float(distance)), abs(float(angle))
    return float(max(minimum, _MJ_PEAK_SPEED * d / cfg.max_speed, np.sqrt(_MJ_PEAK_ACCEL * d / cfg.max_accel),
                     _MJ_PEAK_SPEED * a / cfg.max_angular_speed))


def min_jerk(s: float) -> tuple[float, float]:
    """Minimum-jerk profile and its derivative ``(p, dp/ds)`` for s in [0, 1]."""
    s = min(max(s, 0.0), 1.0)
    return s * s * s * (10 - 15 * s + 6 * s * s), 30 * s * s * (1 - s) ** 2
