"""One dynamic grasp episode: pre-shape, approach, close, lift 30 cm, push, measure.

Conventions (SI units; the paper's cm are converted here)
---------------------------------------------------------
* **Hand reference point**: the site ``grasp_center`` of the hand (:func:`dyngrasp.sim.hand.grasp_center_local`),
  fixed in the hand frame at (0.049, 0.019, -0.035) m from the palm centre: between the opposed
  thumb (which stands about 4.4 cm behind it, toward the wrist, at q = 0) and the index and
  middle pads as they close, 3.5 cm below the palm surface (the depth chosen on training
  shapes; see ``assets/hand/README.md``, "Pre-shape and grasp reference point").
* **Arm**: the wrist moves along straight minimum-jerk segments within the Kinova Gen3's
  speed and acceleration limits (:mod:`dyngrasp.sim.arm`). The approach is a guarded move: when
  the wrist force exceeds the arm's ``guard_force`` the descent stops and the arm then only
  presses with that force while the hand closes, so fingertips and nails can slide along the
  table; the lift starts from where the hand is.
* **Action** ``u = (x, y, z, psi, theta, phi, q)``: the reference point is placed at
  ``centroid + (x, y, z)`` (world axes, m; ``centroid`` is the *perceived* centroid), and the
  hand orientation is ``R = Rz(phi - pi/2) @ Ry(theta) @ Rx(psi)`` (hand frame: x along the
  fingers, y along the knuckle line toward the thumb, z out of the back of the hand; R = I is a
  palm-down hand with its fingers along world +x). So ``phi`` is the yaw of the knuckle line:
  at ``phi = 0`` the palm faces down, the thumb points to world +x and the fingers to world -y.
  ``theta`` is the pitch about the knuckle line (positive tips the fingertips down toward the
  table), ``psi`` the roll about the finger direction. ``q`` is the gesture's generalised DoF.
* **Quality**: during the pushes the object's position in the wrist frame is recorded every
  step; ``x`` is the trace of its covariance in cm^2 (the sum of the variances along the three
  axes), ``Q = 2 (exp(-x) - 0.5)`` in [-1, 1]. A grasp that never lifts the object or drops it
  gets ``x = inf``, ``Q = -1``. **Success**: lifted and ``x < 1 cm^2`` (the object's position
  varies by less than 1 cm RMS), i.e. ``Q > 2 (exp(-1) - 0.5) = -0.264``.
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field

import mujoco
import numpy as np

from dyngrasp.sim import arm as arm_mod
from dyngrasp.sim import gestures, hand
from dyngrasp.sim.actions import check_action, wrist_pose
from dyngrasp.sim.episode import schedule as sch
from dyngrasp.sim.scene import Scene, set_wrist_pose


ARM_Z = arm_mod.ARM_JOINTS.index("arm_z")


@dataclass(frozen=True)
class EpisodeConfig:
    """Timing and thresholds of an episode (seconds, metres, newtons).

    The defaults are the fast settings used for the datasets; :data:`REFERENCE_CONFIG` holds
    the slow, paper-like ones (longer phases, more pushes) that the benchmark compares
    labels against.
    """

    timestep: float = 0.002
    pregrasp_height: float = 0.10  # start of the approach above the grasp pose
    # approach_s and lift_s are the shortest durations; the arm's speed and acceleration
    # limits (dyngrasp.sim.arm.ArmConfig) may make a segment longer
    approach_s: float = 0.25
    settle_after_approach_s: float = 0.05
    close_fingers_s: float = 0.25
    close_thumb_s: float = 0.25
    hold_s: float = 0.1
    lift_height: float = 0.30
    lift_s: float = 0.6
    hold_after_lift_s: float = 0.2
    n_pushes: int = 6
    push_s: float = 0.15
    rest_between_pushes_s: float = 0.05
    push_force_max: float = 5.0
    lifted_min_rise: float = 0.2  # the object rose at least this much with the hand
    drop_distance: float = 0.05  # object further than this from its grasp pose in the wrist frame
    penetration_tol: float = 0.004  # deepest allowed hand-object penetration
    max_speed: float = 20.0  # object speed above which the simulation is deemed exploded (in the hand)
    closing: str = "fingers_first"  # the closing sequence (schedule.CLOSING_SEQUENCES), measured by the hand stage
    guarded: bool = True  # the approach stops when the wrist force exceeds the arm's guard_force
    early_exit: bool = True  # stop as soon as the outcome is certain

    def __post_init__(self):
        if not (0 < self.timestep <= 0.01):
            raise ValueError(f"episode timestep {self.timestep} s outside (0, 0.01] s")
        for k in ("approach_s", "close_fingers_s", "close_thumb_s", "lift_s", "push_s"):
            if getattr(self, k) <= 0:
                raise ValueError(f"episode {k} must be positive")
        if self.n_pushes < 1:
            raise ValueError("episode n_pushes must be >= 1")
        if self.push_force_max < 0:
            raise ValueError("episode push_force_max must be >= 0")
        if self.closing not in sch.CLOSING_SEQUENCES:
            raise ValueError(f"episode closing {self.closing!r} is not one of {', '.join(sch.CLOSING_SEQUENCES)}")

    @classmethod
    def from_params(cls, params: dict) -> "EpisodeConfig":
        """The episode of params ``episode`` (the other fields keep the dataset defaults)."""
        ep = params["episode"]
        return cls(timestep=float(ep["timestep_s"]), lift_height=float(ep["lift_height_m"]),
                   n_pushes=int(ep["n_pushes"]), push_force_max=float(ep["push_force_max_n"]),
                   penetration_tol=float(ep["penetration_tol_m"]))


@dataclass
class Randomization:
    """Sim-to-real randomisation of one episode (scales are multiplicative)."""

    friction_scale: float = 1.0
    mass_scale: float = 1.0
    actuator_scale: float = 1.0

    @staticmethod
    def draw(rng: np.random.Generator, ranges: dict | None) -> "Randomization":
        if not ranges:
            return Randomization()
        return Randomization(**{k: float(rng.uniform(*ranges[k])) for k in
                                ("friction_scale", "mass_scale", "actuator_scale")})


@dataclass
class EpisodeResult:
    Q: float
    success: bool
    x_cm2: float  # trace of the covariance of the object position in the wrist frame [cm^2]
    lifted: bool
    lift_rise_m: float  # how far the object rose with the hand
    failure: str  # "" on success, else one of FAILURE_REASONS
    sim_time_s: float
    wall_time_s: float
    n_steps: int
    max_penetration_m: float
    detail: str = ""  # what exactly went wrong (e.g. which MuJoCo warning)
    push_forces: list = field(default_factory=list)  # (n, 3) N, as applied

    def as_row(self) -> dict:
        d = asdict(self)
        d["push_forces"] = np.asarray(self.push_forces, float).ravel().tolist()
        return d


REFERENCE_CONFIG = EpisodeConfig(approach_s=0.4, settle_after_approach_s=0.1, close_fingers_s=0.3,
                                 close_thumb_s=0.3, hold_s=0.2, lift_s=1.0, hold_after_lift_s=0.3,
                                 n_pushes=10, push_s=0.2, rest_between_pushes_s=0.1,
                                 early_exit=False)


class _Monitor:
    """Honesty checks: NaN, MuJoCo warnings, explosions, hand-object penetration (vectorised)."""

    def __init__(self, model, cfg):
        self.model, self.cfg = model, cfg
        self.hand_geom = hand.hand_geom_mask(model)
        self.obj_geom = hand.body_geom_mask(model, "object")
        self.obj_dof = model.jnt_dofadr[model.joint("object").id]
        self.max_pen = 0.0
        self.reason_detail = ""

    def _pairs(self, data):
        n = data.ncon
        if n == 0:
            return np.zeros(0, bool), np.zeros(0)
        c = data.contact
        ho = hand.contact_mask(self.hand_geom, self.obj_geom, c.geom1[:n], c.geom2[:n])
        return ho, c.dist[:n]

    def check(self, data) -> str:
        qvel = data.qvel
        if not (np.isfinite(data.qpos).all() and np.isfinite(qvel).all()):
            self.reason_detail = "non-finite state"
            return "unstable_simulation"
        counts = data.warning.number
        if counts.any():
            self.reason_detail = f"MuJoCo warning {mujoco.mjtWarning(int(np.argmax(counts > 0))).name}"
            return "unstable_simulation"
        v = qvel[self.obj_dof:self.obj_dof + 3]
        ho, dist = self._pairs(data)
        if float(v @ v) > self.cfg.max_speed ** 2:
            why = sch.speed_failure(int(ho.sum()))
            self.reason_detail = f"object speed {np.sqrt(float(v @ v)):.1f} m/s" + (
                "" if why == "unstable_simulation" else " out of the hand")
            return why
        if ho.any():
            pen = float(-dist[ho].min())
            if pen > self.max_pen:
                self.max_pen = pen
        if self.max_pen > self.cfg.penetration_tol:
            self.reason_detail = f"hand-object penetration {1000 * self.max_pen:.1f} mm"
            return "penetration"
        return ""

    def hand_object_contacts(self, data) -> int:
        ho, _ = self._pairs(data)
        return int(ho.sum())


def pregrasp_collides(scene: Scene, data: mujoco.MjData, pos, quat, gesture: str) -> bool:
    """True if the hand, pre-shaped for ``gesture`` at the pose (pos, quat), touches table or object."""
    m = scene.model
    set_wrist_pose(m, data, pos, quat, teleport=True)
    preshape(m, data, gesture)
    mujoco.mj_forward(m, data)
    n = data.ncon
    if n == 0:
        return False
    hand_geom = hand.hand_geom_mask(m)
    g1, g2 = data.contact.geom1[:n], data.contact.geom2[:n]
    return bool(((hand_geom[g1] | hand_geom[g2]) & (data.contact.dist[:n] < 0)).any())


def preshape(model, data, gesture):
    """Fingers open (q = 0), thumb ab/adduction at the gesture's value: set joints directly."""
    ctrl = hand.gesture_controls(model, gesture, 0.0)
    hand.apply_controls(model, data, ctrl)
    params = hand.tendon_params(model)
    targets = gestures.joint_targets(gesture, 0.0)
    data.joint("thumb_aa").qpos[0] = targets["thumb_aa"]
    for d, joints in hand.FINGER_JOINTS.items():
        angle = targets["thumb_fe" if d == "thumb" else d]
        for j, a in zip(joints, params[d].free_air_joint_angles(angle)):
            data.joint(j).qpos[0] = a
    for joints in hand.FINGER_JOINTS.values():
        for j in joints:
            data.joint(j).qvel[0] = 0.0


def check_timestep(model: mujoco.MjModel, cfg: EpisodeConfig) -> float:
    """The scene's timestep, which must be the episode's: it is set once, when the scene is built
    (``SceneConfig.timestep``; :func:`dyngrasp.datasets.dataset.settled_scene` builds at the episode's)."""
    if abs(model.opt.timestep - cfg.timestep) > 1e-12:
        raise ValueError(f"the scene was built at timestep {model.opt.timestep} s but the episode runs at "
                         f"{cfg.timestep} s: build the scene with SceneConfig(timestep={cfg.timestep})")
    return model.opt.timestep


def run_episode(scene: Scene, initial_state: np.ndarray, centroid, gesture: str, action,
                rng: np.random.Generator, cfg: EpisodeConfig = EpisodeConfig(),
                randomization: Randomization | None = None, recorder=None) -> EpisodeResult:
    """Simulate one grasp of the object in ``scene`` on the CPU (the schedule of
    :mod:`dyngrasp.sim.episode.schedule`).

    Args:
        scene: the compiled scene with the object (built at ``cfg.timestep``).
        initial_state: the full physics state (``mj_getState`` with ``mjSTATE_PHYSICS``) of the settled
            scene; the episode starts from it, so grasps of one placement are independent.
        centroid: the perceived object centroid (world, m) that the action is relative to.
        gesture: ``"medium_wrap"``, ``"power"`` or ``"precision"``.
        action: ``(x, y, z, psi, theta, phi, q)`` (:mod:`dyngrasp.sim.actions`).
        rng: draws the push forces (its first draws).
        cfg: phase durations and thresholds.
        randomization: friction, mass and actuator scales (default: nominal physics).
        recorder: ``recorder(phase, model, data)``, called after every step (for figures).

    Returns:
        The :class:`EpisodeResult`: Q, success, the failure reason, x, lift rise, steps, penetration.

    Raises:
        ValueError: a bad gesture or action, or a scene built at another timestep.
    """
    t_wall = time.perf_counter()
    gestures.check_gesture(gesture)
    a = check_action(action)
    m = scene.model
    dt = check_timestep(m, cfg)
    rnd = randomization or Randomization()
    saved = _apply_randomization(m, rnd)
    try:
        return _CpuEpisode(scene, initial_state, centroid, gesture, a, rng, cfg, dt, recorder, t_wall).run()
    finally:
        _restore(m, saved)


def randomized_fields(m, rnd: Randomization) -> dict[str, np.ndarray]:
    """The model fields an episode's randomisation changes, with their randomised values: every
    geom's sliding friction, the object's mass and inertia, the six hand actuators' force limits
    (the arm's limits are the arm's)."""
    friction = m.geom_friction.copy()
    friction[:, 0] *= rnd.friction_scale
    ob = m.body("object").id
    mass, inertia = m.body_mass.copy(), m.body_inertia.copy()
    mass[ob] *= rnd.mass_scale
    inertia[ob] *= rnd.mass_scale
    forcerange = m.actuator_forcerange.copy()
    for name in hand.ACTUATORS:
        forcerange[m.actuator(name).id] *= rnd.actuator_scale
    return {"geom_friction": friction, "body_mass": mass, "body_inertia": inertia,
            "actuator_forcerange": forcerange}


def _apply_randomization(m, rnd: Randomization):
    fields = randomized_fields(m, rnd)
    saved = {k: getattr(m, k).copy() for k in fields}
    for k, v in fields.items():
        getattr(m, k)[:] = v
    return saved


def _restore(m, saved):
    for k, v in saved.items():
        getattr(m, k)[:] = v


def draw_push_forces(rng: np.random.Generator, cfg: EpisodeConfig) -> np.ndarray:
    """The episode's ``n_pushes`` push forces (N, n x 3): directions uniform on the sphere,
    magnitudes uniform in [0, push_force_max]; the first draws of an episode's ``rng``."""
    forces = rng.normal(size=(cfg.n_pushes, 3))
    forces /= np.linalg.norm(forces, axis=1, keepdims=True)
    forces *= rng.uniform(0.0, cfg.push_force_max, size=(cfg.n_pushes, 1))
    return forces


@dataclass
class Start:
    """An episode's start, before its first step (both steppers begin here)."""

    data: mujoco.MjData  # at the pre-grasp pose, pre-shaped, forward-computed
    forces: np.ndarray  # the push forces (n_pushes x 3, N)
    obj_z0: float  # the object's height before the grasp
    infeasible: bool  # the pre-shaped hand collides at the pre-grasp pose
    q_pre: np.ndarray  # arm joint values at the pre-grasp pose
    q_grasp: np.ndarray  # and at the grasp pose
    open_ctrl: dict  # the gesture's controls at q = 0
    close_ctrl: dict  # and at the action's q


def prepare_start(scene: Scene, initial_state: np.ndarray, centroid, gesture: str, a: np.ndarray,
                  rng: np.random.Generator, cfg: EpisodeConfig) -> Start:
    """The push forces (the first draws of ``rng``), the pre-grasp collision check, then the hand
    teleported to the pre-grasp pose ``pregrasp_height`` above the grasp pose and pre-shaped."""
    m = scene.model
    d = mujoco.MjData(m)
    mujoco.mj_setState(m, d, initial_state, mujoco.mjtState.mjSTATE_PHYSICS)
    mujoco.mj_forward(m, d)
    forces = draw_push_forces(rng, cfg)
    pos, quat = wrist_pose(centroid, a)
    obj_z0 = float(d.body("object").xipos[2])
    pre = pos + np.array([0.0, 0.0, cfg.pregrasp_height])
    infeasible = pregrasp_collides(scene, d, pre, quat, gesture)
    # restore the object state (pregrasp_collides only moved the hand)
    mujoco.mj_setState(m, d, initial_state, mujoco.mjtState.mjSTATE_PHYSICS)
    set_wrist_pose(m, d, pre, quat, teleport=True)
    preshape(m, d, gesture)
    mujoco.mj_forward(m, d)
    return Start(d, forces, obj_z0, infeasible, arm_mod.joint_values(pre, quat), arm_mod.joint_values(pos, quat),
                 hand.gesture_controls(m, gesture, 0.0), hand.gesture_controls(m, gesture, float(a[6])))


class _CpuEpisode:
    """The schedule stepped on one ``MjData``."""

    FINGERS = ("index", "middle", "ring", "little")

    def __init__(self, scene, initial_state, centroid, gesture, a, rng, cfg, dt, recorder, t_wall):
        self.scene, self.m, self.cfg, self.dt = scene, scene.model, cfg, dt
        self.recorder, self.t_wall = recorder, t_wall
        self.start = prepare_start(scene, initial_state, centroid, gesture, a, rng, cfg)
        self.d = self.start.data
        self.steps = 0
        self.mon = _Monitor(self.m, cfg)
        self.arm = arm_mod.Arm(self.m)
        self.arm_cfg = scene.config.arm
        self.hand_id, self.obj_id = self.m.body("hand").id, self.m.body("object").id
        self.guard_stopped, self.guard_q = False, None
        self.rise = 0.0
        self.rel0 = None
        self.samples = []

    # ------------------------------------------------------------------ state
    def rel_pos(self):
        d = self.d
        R = d.xmat[self.hand_id].reshape(3, 3)
        return R.T @ (d.xipos[self.obj_id] - d.xpos[self.hand_id])

    def dropped(self) -> bool:
        return np.linalg.norm(self.rel_pos() - self.rel0) > self.cfg.drop_distance

    def obj_rise(self) -> float:
        return float(self.d.body("object").xipos[2]) - self.start.obj_z0

    def result(self, failure, lifted=False, rise=0.0, x=np.inf) -> EpisodeResult:
        return EpisodeResult(Q=sch.episode_quality(failure, x), success=(not failure), x_cm2=float(x), lifted=lifted,
                             lift_rise_m=float(rise), failure=failure, sim_time_s=self.steps * self.dt,
                             wall_time_s=time.perf_counter() - self.t_wall, n_steps=self.steps,
                             max_penetration_m=self.mon.max_pen,
                             detail=self.mon.reason_detail if failure else "",
                             push_forces=self.start.forces.tolist())

    # ------------------------------------------------------------------ the arm and the hand
    def segment(self, q0, q1, seconds):
        """Servo targets along the straight segment q0 -> q1 (minimum jerk, ``seconds`` long)."""
        dq = q1 - q0
        command, d = self.arm.command, self.d

        def each(s):
            p, dp = arm_mod.min_jerk(s)
            command(d, q0 + p * dq, dp / seconds * dq)
        return each

    def press(self):
        """After the guard has tripped: fingers and nails may press on the table, the arm only
        with the guard force."""
        self.arm.press(self.d, self.guard_q, self.arm_cfg.guard_force)

    def approach_guarded(self, approach):
        def each(s):
            if self.guard_stopped:
                return
            if self.cfg.guarded and s > 0 and self.arm.wrist_force_norm(self.d) > self.arm_cfg.guard_force:
                self.guard_stopped = True  # a guarded move: stop where the hand is, then press lightly
                self.guard_q = self.arm.q(self.d)
                self.press()
                return
            approach(s)
        return each

    def ramp(self, digits):
        """The digits' controls from open to closed along a minimum-jerk profile (written by
        actuator index: the same numbers as ``hand.apply_controls`` by name)."""
        st, m, d = self.start, self.m, self.d
        ids = np.array([m.actuator(f).id for f in digits])
        lo = np.array([st.open_ctrl[f] for f in digits], float)
        span = np.array([st.close_ctrl[f] - st.open_ctrl[f] for f in digits], float)
        ctrl = d.ctrl

        def each(s):
            ctrl[ids] = lo + arm_mod.min_jerk(s)[0] * span
        return each

    # ------------------------------------------------------------------ one phase
    def run_phase(self, phase: sch.Phase, each=None) -> str:
        """Step ``phase``; the failure it ends with ("" if none)."""
        m, d = self.m, self.d
        ob = self.obj_id
        if phase.sample:  # push phases set (or clear) the force on the object
            d.xfrc_applied[ob, :3] = self.start.forces[phase.push] if phase.push >= 0 else 0.0
        # the loop runs once per step: what does not change within the phase is looked up once
        step, check, recorder, name = mujoco.mj_step, self.mon.check, self.recorder, phase.name
        fraction, press = phase.fraction, phase.guarded_press
        drop_tests = self.cfg.early_exit and phase.drop_test_every
        for k in range(phase.steps):
            if each is not None:
                each(fraction(k))
            if press and self.guard_stopped:
                self.press()
            step(m, d)
            self.steps += 1
            if recorder is not None:
                recorder(name, m, d)
            if sch.is_check_step(self.steps, phase, k):
                bad = check(d)
                if bad == sch.LEFT_HAND:
                    return sch.drop_failure(phase, self.obj_rise())
                if bad:
                    return bad
            if phase.sample:
                self.samples.append(self.rel_pos())
            if drop_tests and sch.is_drop_test_step(phase, k) and self.dropped():
                return sch.drop_failure(phase, self.obj_rise())
        if self.cfg.early_exit and phase.drop_test_at_end and self.dropped():
            return "dropped_during_push"
        return ""

    # ------------------------------------------------------------------ the episode
    def run(self) -> EpisodeResult:
        cfg, st = self.cfg, self.start
        if st.infeasible:
            return self.result("infeasible_pregrasp")
        approach_s = sch.approach_seconds(cfg, self.arm_cfg, arm_mod.segment_duration)
        each = {sch.APPROACH: self.approach_guarded(self.segment(st.q_pre, st.q_grasp, approach_s)),
                sch.CLOSE_FINGERS: self.ramp(self.FINGERS), sch.CLOSE_THUMB: self.ramp(("thumb_fe",))}
        for phase in sch.grasp_phases(cfg, self.dt, approach_s):
            bad = self.run_phase(phase, each.get(phase.name))
            if bad:
                return self.result(bad)
        # object pose relative to the wrist at the end of the grasp
        self.rel0 = self.rel_pos()
        if cfg.early_exit and self.mon.hand_object_contacts(self.d) == 0:
            return self.result("not_lifted")

        # lift straight up from where the arm is holding the hand now
        q_low = self.d.ctrl[self.arm.act].copy()
        if self.guard_q is not None:  # after a guarded stop, from where the hand is
            q_low = self.guard_q.copy()
            q_low[ARM_Z] = self.d.qpos[self.arm.qadr[ARM_Z]]
        q_top = q_low + np.array([0.0, 0.0, cfg.lift_height, 0.0, 0.0, 0.0])
        lift_s = sch.lift_seconds(cfg, self.arm_cfg, arm_mod.segment_duration)
        lift = self.segment(q_low, q_top, lift_s)
        for phase in sch.lift_phases(cfg, self.dt, lift_s):
            bad = self.run_phase(phase, lift if phase.name == sch.LIFT else None)
            if bad:
                return self.result(bad, rise=self.obj_rise() if bad in ("not_lifted", "dropped_during_lift") else 0.0)
        rise = self.obj_rise()
        if not sch.held_after_lift(rise, self.dropped(), cfg):
            return self.result(sch.lift_failure(rise), rise=rise)

        # pushes: random forces at the object's centre of mass, position recorded in the wrist frame
        for phase in sch.push_phases(cfg, self.dt):
            bad = self.run_phase(phase)
            if bad:
                self.d.xfrc_applied[self.obj_id, :3] = 0.0
                return self.result(bad, lifted=True, rise=rise)
        self.d.xfrc_applied[self.obj_id, :3] = 0.0
        if self.dropped():
            return self.result("dropped_during_push", lifted=True, rise=rise)
        x = sch.position_variance_cm2(self.samples)
        return self.result(sch.push_outcome(x), lifted=True, rise=rise, x=x)
