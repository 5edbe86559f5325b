"""The simulated twin of the rig: the arm, the hand and the depth camera on the project's MuJoCo scene.

* :class:`TwinArm` is the scene's wrist (the compliant, force-limited servo arm of
  :mod:`dyngrasp.sim.arm`) driven the way the Kinova is: straight Cartesian moves of the hand
  frame at a capped speed (minimum-jerk, within the Gen3's speed and acceleration limits),
  guarded moves that stop on a wrist force, ``stop`` holding the pose, poses taken and
  reported in the arm's base frame (``T_table_base`` in the rig).
* :class:`TwinHand` drives the six hand actuators by normalised set-points, as the serial
  firmware does, and reads their positions and tendon forces back.
* :class:`TwinCamera` is a pinhole depth camera at ``T_table_camera`` (not necessarily above
  the table) with a RealSense's colour-aligned intrinsics, ray-cast against the table and the
  object; depth noise and holes are those of :class:`Perturbation`.

Everything is synchronous: a device call steps the simulation until the motion ends, so a
twin run is deterministic given its seed. :class:`Perturbation` holds what a real setup gets
wrong (calibration, depth noise and holes, arm latency and pose error, hand strength); the
robustness study (:mod:`.robustness`) sweeps it.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import mujoco
import numpy as np
from scipy.ndimage import maximum_filter, minimum_filter

from dyngrasp.sim import arm as arm_mod
from dyngrasp.plan.planner import ArmReach
from dyngrasp.sim import hand as hand_mod
from dyngrasp.sim.geometry import mat_to_quat
from . import transforms as tf
from .interfaces import (HAND_ACTUATORS, Arm, ArmState, DepthCamera, DepthFrame, Hand, HandReading,
                         HardwareError, Intrinsics, MoveResult, denormalise, normalise)

# A RealSense D435's colour stream at 640 x 480 (depth aligned to it): fx = fy ~ 615 px, as librealsense
# reports for that mode, which is a 55 x 43 deg field of view (2 atan(320 / 615) by 2 atan(240 / 615)).
D435_COLOR_640 = Intrinsics(width=640, height=480, fx=615.0, fy=615.0, cx=319.5, cy=239.5)


@dataclass(frozen=True)
class Perturbation:
    """What a real rig gets wrong, applied to one twin run (SI units).

    * ``calibration_m`` / ``calibration_rad``: the calibration's error: the believed camera
      pose is the true one moved by exactly this distance (random direction) and turned by
      exactly this angle (random axis); the believed arm base is moved by the same distance;
    * ``depth_noise_m``: Gaussian depth noise (standard deviation); ``depth_holes``: fraction
      of pixels without depth at random, plus, at depth edges (where a stereo camera loses
      its match), ``10 x depth_holes`` of the edge pixels;
    * ``arm_latency_s``: the arm reacts this late to every command and to the guard's force;
    * ``arm_pose_error_m``: the hand ends this far from where it was sent (random direction,
      fixed for a run: a kinematic calibration error of the arm);
    * ``hand_strength``: the hand motors' force limit, times this.
    """

    calibration_m: float = 0.0
    calibration_rad: float = 0.0
    depth_noise_m: float = 0.0
    depth_holes: float = 0.0
    arm_latency_s: float = 0.0
    arm_pose_error_m: float = 0.0
    hand_strength: float = 1.0

    def __post_init__(self):
        for k in ("calibration_m", "calibration_rad", "depth_noise_m", "depth_holes", "arm_latency_s",
                  "arm_pose_error_m"):
            v = getattr(self, k)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"perturbation {k} must be >= 0, got {v}")
        if self.depth_holes > 0.1:
            raise ValueError("perturbation depth_holes must be at most 0.1 (10 % of the pixels)")
        if not (0 < self.hand_strength <= 2):
            raise ValueError(f"perturbation hand_strength must be in (0, 2], got {self.hand_strength}")


@dataclass(frozen=True)
class RigGeometry:
    """Where the devices truly are (table frame), as a lab would measure its setup.

    The camera looks from ``camera_position`` at ``camera_target`` and the arm's base stands at
    ``base_position`` turned by ``base_yaw``, unless full transforms ``T_camera`` / ``T_base`` are
    given (:meth:`from_calibration`: the twin of a lab's own rig, from its calibration file).
    """

    camera_position: tuple = (0.10, 0.0, 0.60)  # m: above the table, 9.5 deg off the vertical
    camera_target: tuple = (0.0, 0.0, 0.0)
    intrinsics: Intrinsics = D435_COLOR_640
    base_position: tuple = tuple(ArmReach().base)  # m: the arm's base beside the table (the planner's)
    base_yaw: float = 0.0  # rad
    T_camera: tuple | None = None  # 4 x 4 (nested tuples), overrides the camera's position and target
    T_base: tuple | None = None  # 4 x 4, overrides the base's position and yaw

    @classmethod
    def from_calibration(cls, cal) -> "RigGeometry":
        """The rig a calibration describes (:class:`.calibration.Calibration`)."""
        as_t = lambda T: tuple(map(tuple, tf.check(T).tolist()))  # noqa: E731
        return cls(intrinsics=cal.intrinsics, T_camera=as_t(cal.T_table_camera), T_base=as_t(cal.T_table_base))

    def T_table_camera(self) -> np.ndarray:
        if self.T_camera is not None:
            return np.array(self.T_camera, float)
        return tf.look_at(self.camera_position, self.camera_target)

    def T_table_base(self) -> np.ndarray:
        if self.T_base is not None:
            return np.array(self.T_base, float)
        return tf.make(tf.rot_z(self.base_yaw), self.base_position)


class TwinRig:
    """One simulated rig: a settled scene with the object, its true geometry and a perturbation."""

    def __init__(self, scene, data, geometry: RigGeometry = RigGeometry(),
                 perturbation: Perturbation = Perturbation(), rng: np.random.Generator | None = None,
                 arm_config: arm_mod.ArmConfig | None = None):
        self.scene, self.model, self.data = scene, scene.model, data
        self.geometry = geometry
        self.perturbation = perturbation
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.arm_config = arm_config or scene.config.arm
        self.on_step = None  # called after every step (tests inject interrupts here)
        self.board = None  # where the ChArUco board is for calibration: None, "table" or "hand"
        m = self.model
        for a in HAND_ACTUATORS:  # the hand's motors, scaled by the perturbation's strength
            m.actuator_forcerange[m.actuator(a).id] *= perturbation.hand_strength
        self.dt = m.opt.timestep
        self._warnings0 = data.warning.number.copy()

    def unstable(self) -> str:
        """The MuJoCo warning raised since the rig was made ("" if none): an unstable simulation
        (MuJoCo then resets the state), which a run must report rather than count."""
        new = self.data.warning.number - self._warnings0
        for w in (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQPOS):
            if new[int(w)] > 0:
                return w.name
        return ""

    @property
    def time(self) -> float:
        return float(self.data.time)

    def step(self, n: int = 1) -> None:
        for _ in range(int(n)):
            mujoco.mj_step(self.model, self.data)
            if self.on_step is not None:
                self.on_step(self)

    def sleep(self, seconds: float) -> None:
        self.step(max(0, int(round(seconds / self.dt))))

    def object_height(self) -> float:
        return float(self.data.body("object").xipos[2])

    def hand_object_contacts(self) -> int:
        """How many contacts the hand has with the object now."""
        from dyngrasp.sim.hand import is_hand_body

        m, d = self.model, self.data
        ob = m.body("object").id
        n = 0
        for c in d.contact[:d.ncon]:
            b1, b2 = m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]
            if (b1 == ob and is_hand_body(m, b2)) or (b2 == ob and is_hand_body(m, b1)):
                n += 1
        return n

    def devices(self) -> tuple["TwinArm", "TwinHand", "TwinCamera"]:
        return TwinArm(self), TwinHand(self), TwinCamera(self)


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


class TwinArm(Arm):
    """The Kinova stand-in: Cartesian moves of the hand frame in the base frame (see the module)."""

    def __init__(self, rig: TwinRig):
        self.rig = rig
        self.arm = arm_mod.Arm(rig.model)
        self.T_table_base = rig.geometry.T_table_base()
        p = rig.perturbation
        # the arm's kinematic error: a fixed offset of where the hand really goes
        self.offset = np.zeros(3)
        if p.arm_pose_error_m > 0:
            d = rig.rng.normal(size=3)
            self.offset = p.arm_pose_error_m * d / np.linalg.norm(d)
        self.fault = ""

    def _table_pose(self) -> np.ndarray:
        d = self.rig.data.body("hand")
        return tf.make(d.xmat.reshape(3, 3), d.xpos)

    def state(self) -> ArmState:
        T = tf.inv(self.T_table_base) @ self._table_pose()
        wrench = np.zeros(6)
        wrench[:3] = self.arm.wrist_force(self.rig.data)
        return ArmState(pose=T, fault=self.fault, wrench=wrench, timestamp=self.rig.time)

    def clear_faults(self) -> None:
        self.fault = ""

    def stop(self) -> None:
        self.arm.hold(self.rig.data)

    def move_to(self, pose, speed: float, stop_force: float | None = None) -> MoveResult:
        rig, d = self.rig, self.rig.data
        if self.fault:
            raise HardwareError(f"arm in fault: {self.fault}")
        T = self.T_table_base @ tf.check(pose, "arm target")
        q1 = arm_mod.joint_values(T[:3, 3] + self.offset, mat_to_quat(T[:3, :3]))
        q0 = d.ctrl[self.arm.act].copy()
        dq = q1 - q0
        dq[3:] = _wrap(dq[3:])
        cfg = replace(self.rig.arm_config, max_speed=min(float(speed), self.rig.arm_config.max_speed))
        dist = float(np.linalg.norm(dq[:3]))
        duration = arm_mod.segment_duration(dist, cfg, angle=float(np.abs(dq[3:]).max()))
        lag = int(round(rig.perturbation.arm_latency_s / rig.dt))
        t0 = rig.time
        rig.step(lag)  # the command arrives late
        n = max(1, int(round(duration / rig.dt)))
        forces = []  # the guard sees the force ``lag`` steps late
        stopped = False
        for k in range(n):
            p, dp = arm_mod.min_jerk(k / max(n - 1, 1))
            self.arm.command(d, q0 + p * dq, dp / duration * dq)
            rig.step()
            if stop_force is not None:
                forces.append(float(np.linalg.norm(self.arm.wrist_force(d))))
                seen = forces[-1 - lag] if len(forces) > lag else 0.0
                if k > 0 and seen > stop_force:
                    self.stop()
                    stopped = True
                    break
        if not stopped:
            rig.sleep(0.1)  # settle on the target
        Tm = self.state().pose
        err, ang = tf.error(Tm, np.asarray(pose, float))
        return MoveResult(reached=bool(err < 0.005 and ang < np.deg2rad(2.0) and not stopped),
                          stopped_by_force=stopped, pose=Tm, duration_s=rig.time - t0)


class TwinHand(Hand):
    def __init__(self, rig: TwinRig):
        self.rig = rig

    def set_targets(self, targets: dict[str, float], duration_s: float) -> None:
        rig, m, d = self.rig, self.rig.model, self.rig.data
        goal = denormalise(targets)
        start = {a: float(d.actuator(a).ctrl[0]) for a in goal}
        n = max(1, int(round(duration_s / rig.dt)))
        for k in range(n):
            s = arm_mod.min_jerk(k / max(n - 1, 1))[0]
            hand_mod.apply_controls(m, d, {a: start[a] + s * (goal[a] - start[a]) for a in goal})
            rig.step()

    def read(self) -> HandReading:
        d = self.rig.data
        cur = normalise({a: float(d.actuator(a).length[0]) for a in HAND_ACTUATORS})
        return HandReading(positions=np.array([cur[a] for a in HAND_ACTUATORS]),
                           efforts=np.array([float(d.actuator(a).force[0]) for a in HAND_ACTUATORS]),
                           effort_unit="N", timestamp=self.rig.time)

    def stop(self) -> None:
        d = self.rig.data
        for a in HAND_ACTUATORS:
            d.actuator(a).ctrl[0] = d.actuator(a).length[0]


class TwinCamera(DepthCamera):
    """A pinhole depth camera at the rig's true camera pose, ray-cast (no GL context)."""

    def __init__(self, rig: TwinRig):
        self.rig = rig
        K = rig.geometry.intrinsics
        self.intrinsics = K
        u, v = np.meshgrid(np.arange(K.width, dtype=float), np.arange(K.height, dtype=float))
        # OpenCV camera frame rays (pixel centres at integer coordinates) with a unit optical-axis component: mj_multiRay's distance is the depth
        self._rays = np.stack([(u - K.cx) / K.fx, (v - K.cy) / K.fy, np.ones_like(u)], -1).reshape(-1, 3)
        self._n = len(self._rays)
        self._groups = np.array([1, 0, 1, 0, 0, 0], np.uint8)  # table (0) and visual meshes (2)
        self._geomid = np.zeros(self._n, np.int32)
        self._dist = np.zeros(self._n, np.float64)

    def capture(self) -> DepthFrame:
        rig = self.rig
        T = rig.geometry.T_table_camera()
        vec = np.ascontiguousarray(self._rays @ T[:3, :3].T)
        mujoco.mj_forward(rig.model, rig.data)
        mujoco.mj_multiRay(rig.model, rig.data, T[:3, 3].astype(np.float64), vec.ravel(), self._groups, 1, -1,
                           self._geomid, self._dist, None, self._n, 5.0)
        K = self.intrinsics
        depth = np.where(self._geomid >= 0, self._dist, 0.0).reshape(K.height, K.width)
        depth = add_sensor_errors(depth, rig.perturbation, rig.rng)
        return DepthFrame(depth=depth.astype(np.float32), intrinsics=K, timestamp=rig.time)

    def capture_color(self) -> tuple[np.ndarray, Intrinsics]:
        """The board as the camera sees it (a synthetic greyscale image of the printed board,
        warped by the true camera pose; the scene itself is not rendered)."""
        mujoco.mj_forward(self.rig.model, self.rig.data)
        return _board_color(self.rig, self.rig.geometry.T_table_camera(), self.intrinsics), self.intrinsics


def add_sensor_errors(depth: np.ndarray, p: Perturbation, rng: np.random.Generator) -> np.ndarray:
    """Depth noise and holes of a stereo depth camera (see :class:`Perturbation`); 0 = no data."""
    depth = np.array(depth, np.float64)
    valid = depth > 0
    if p.depth_noise_m > 0:
        depth[valid] += rng.normal(0.0, p.depth_noise_m, int(valid.sum()))
    if p.depth_holes > 0:
        lo, hi = minimum_filter(np.where(valid, depth, np.inf), 3), maximum_filter(depth, 3)
        edge = (hi - lo) > 0.01
        drop = rng.random(depth.shape) < np.where(edge, min(1.0, 10 * p.depth_holes), p.depth_holes)
        depth[drop] = 0.0
    depth[~valid] = 0.0
    return depth


def _board_color(rig: "TwinRig", T_table_cam: np.ndarray, K: Intrinsics) -> np.ndarray:
    from . import calibration as cb

    if rig.board == "table":
        T_table_board, cfg = cb.T_table_board(cb.TABLE_BOARD), cb.TABLE_BOARD
    elif rig.board == "hand":
        d = rig.data.body("hand")
        T_table_board = tf.make(d.xmat.reshape(3, 3), d.xpos) @ cb.T_hand_board(cb.HAND_BOARD)
        cfg = cb.HAND_BOARD
    else:
        return np.full((K.height, K.width), 120, np.uint8)
    return cb.synthetic_view(cfg, K, tf.inv(T_table_cam) @ T_table_board, rig.rng)
