"""Batched grasp episodes on MuJoCo Warp (the optional ``gpu`` extra): many grasps of one scene at once.

:func:`run_batch` simulates the episodes of :func:`dyngrasp.sim.episode.cpu.run_episode` for ``B`` grasp
actions on one settled scene as ``B`` worlds of one MJWarp model, on a GPU when Warp sees one and
on Warp's CPU device otherwise (slow: for tests and the equivalence check). Everything that is not
physics is the CPU episode's own code: the action's wrist pose, the pre-grasp collision check and
the pre-shape (on a MuJoCo ``MjData``), the push forces drawn from each grasp's generator in the
same order, the randomisation (:func:`dyngrasp.sim.episode.cpu.randomized_fields`, as per-world model
fields), the arm's servo commands and its guarded descent (:class:`dyngrasp.sim.arm.Arm`), the phase
schedule and its step counts, and the honesty checks (non-finite state, MJWarp's overflow flags in
place of MuJoCo's warnings, an exploding object speed, hand-object penetration),
every :data:`~dyngrasp.sim.episode.schedule.CHECK_PERIOD_S` of simulated time as on the CPU. A world whose outcome is certain leaves
the batch (masked: it is no longer commanded, checked or measured) while the others go on; the
loop ends when none is left.

MJWarp computes in float32 and is not bit-deterministic on a GPU, so its labels agree with the CPU
labels rather than equal them: ``benchmarks/gpu_equivalence.py`` measures the agreement (success
agreement, Q correlation) on the same episodes and writes ``metrics/gpu_equivalence.json``.
:func:`generate` writes a dataset (``backend = "mjwarp"`` in its hash, so it never mixes with CPU
shards) through :func:`dyngrasp.datasets.dataset.generate`, one object's grasps per batch.

Install with ``pip install -e '.[gpu]'`` (``mujoco-warp`` 4.0.0 needs ``mujoco >= 3.13``; the lock has
4.0.1, and ``warp-lang`` 1.20.1). Nothing else in dyngrasp imports this module.
"""
from __future__ import annotations

import time

import numpy as np

from dyngrasp.sim import arm as arm_mod
from dyngrasp.sim import gestures, hand
from dyngrasp.sim.actions import check_action
from dyngrasp.sim.episode import schedule as sch
from dyngrasp.sim.episode.cpu import (EpisodeConfig, EpisodeResult, Randomization, check_timestep, prepare_start,
                                      randomized_fields)

BATCHED_FIELDS = ("geom_friction", "body_mass", "body_inertia", "actuator_forcerange")
FINGERS = tuple(d for d in hand.DIGITS if d != "thumb")  # the four tendon-driven fingers
# MJWarp's per-world overflow bits that make a step untrustworthy (MuJoCo's contact and constraint
# "full" warnings); hitting the solver's iteration limit is not one (MuJoCo does not warn either)
_BAD_OVERFLOW = ("NEFC", "NJMAX_NNZ", "BROADPHASE", "NARROWPHASE", "CCD", "NVMAX", "EPA_HORIZON")


def available() -> bool:
    """True if the ``gpu`` extra (mujoco-warp and warp-lang) is installed."""
    from importlib.util import find_spec

    return find_spec("mujoco_warp") is not None and find_spec("warp") is not None


def _warp():
    try:
        import mujoco_warp as mjw
        import warp as wp
    except ImportError as exc:
        raise ImportError("the MJWarp backend needs the gpu extra: pip install -e '.[gpu]'") from exc
    wp.config.quiet = True
    return wp, mjw


def default_device() -> str:
    """``cuda:0`` when Warp sees a CUDA GPU, else ``cpu`` (Warp's CPU device)."""
    wp, _ = _warp()
    wp.init()
    return "cuda:0" if wp.get_cuda_device_count() > 0 else "cpu"


def gpu_name() -> str | None:
    """The CUDA device's name, None without one."""
    wp, _ = _warp()
    wp.init()
    return wp.get_device("cuda:0").name if wp.get_cuda_device_count() > 0 else None


def run_batch(scene, initial_state: np.ndarray, centroid, gesture: str, actions, rngs,
              cfg: EpisodeConfig = EpisodeConfig(), randomizations=None, device: str | None = None,
              nconmax: int = 64, njmax: int = 400) -> list[EpisodeResult]:
    """The episodes of ``actions`` (B x 7) on ``scene`` from ``initial_state``, as B MJWarp worlds.

    ``rngs[b]`` draws world b's push forces (as ``run_episode``'s ``rng``), ``randomizations[b]``
    its randomisation. ``nconmax``/``njmax``: contacts and constraint rows allotted per world (a
    world that needs more is reported ``unstable_simulation`` with the overflow named, never
    silently truncated). Returns one :class:`~dyngrasp.sim.episode.cpu.EpisodeResult` per action, in order;
    ``wall_time_s`` is the batch's wall time divided among its worlds.
    """
    wp, mjw = _warp()
    t_wall = time.perf_counter()
    gestures.check_gesture(gesture)
    acts = [check_action(a) for a in actions]
    B = len(acts)
    if B == 0:
        return []
    if len(rngs) != B:
        raise ValueError(f"{B} actions but {len(rngs)} generators")
    rnds = list(randomizations) if randomizations is not None else [Randomization()] * B
    if len(rnds) != B:
        raise ValueError(f"{B} actions but {len(rnds)} randomizations")
    m = scene.model
    dt = check_timestep(m, cfg)
    prep = [prepare_start(scene, initial_state, centroid, gesture, a, r, cfg) for a, r in zip(acts, rngs)]
    forces = np.stack([p.forces for p in prep])  # (B, n_pushes, 3)
    device = device or default_device()

    # the per-world state of the episode
    failure = np.array([""] * B, dtype=object)
    detail = np.array([""] * B, dtype=object)
    done = np.array([p.infeasible for p in prep])
    failure[done] = "infeasible_pregrasp"
    n_steps = np.zeros(B, int)
    lifted = np.zeros(B, bool)
    rise = np.zeros(B)
    x_cm2 = np.full(B, np.inf)
    max_pen = np.zeros(B)
    if done.all():
        return _results(prep, failure, detail, lifted, rise, x_cm2, n_steps, max_pen, dt, t_wall)

    with wp.ScopedDevice(device):
        mw = mjw.put_model(m, batch_sizes={k: B for k in BATCHED_FIELDS})
        for k in BATCHED_FIELDS:
            vals = np.stack([randomized_fields(m, r)[k] for r in rnds])
            getattr(mw, k).assign(vals.astype(np.float32))
        dw = mjw.put_data(m, prep[0].data, nworld=B, nconmax=nconmax, njmax=njmax)
        dw.qpos.assign(np.stack([p.data.qpos for p in prep]).astype(np.float32))
        dw.qvel.assign(np.stack([p.data.qvel for p in prep]).astype(np.float32))
        if m.na:
            dw.act.assign(np.stack([p.data.act for p in prep]).astype(np.float32))
        ctrl = np.stack([p.data.ctrl.copy() for p in prep])  # (B, nu), float64 here, float32 on the device
        ep = _Episode(m, mw, dw, mjw, wp, scene.config.arm, cfg, ctrl)
        ep.run(prep, forces, done, failure, detail, lifted, rise, x_cm2, n_steps, max_pen)
    return _results(prep, failure, detail, lifted, rise, x_cm2, n_steps, max_pen, dt, t_wall)


def _results(prep, failure, detail, lifted, rise, x_cm2, n_steps, max_pen, dt, t_wall) -> list[EpisodeResult]:
    wall = (time.perf_counter() - t_wall) / len(prep)
    out = []
    for b, p in enumerate(prep):
        f = str(failure[b])
        x = float(x_cm2[b])
        out.append(EpisodeResult(Q=sch.episode_quality(f, x), success=not f, x_cm2=x, lifted=bool(lifted[b]), lift_rise_m=float(rise[b]),
                                 failure=f, sim_time_s=int(n_steps[b]) * dt, wall_time_s=wall,
                                 n_steps=int(n_steps[b]), max_penetration_m=float(max_pen[b]),
                                 detail=str(detail[b]) if f else "", push_forces=p.forces.tolist()))
    return out


class _Episode:
    """The CPU episode's phases over B worlds; ``alive`` masks the worlds still running."""

    def __init__(self, m, mw, dw, mjw, wp, arm_cfg, cfg: EpisodeConfig, ctrl):
        self.m, self.mw, self.dw, self.mjw, self.wp = m, mw, dw, mjw, wp
        self.arm_cfg, self.cfg = arm_cfg, cfg
        self.arm = arm_mod.Arm(m)
        self.ctrl = ctrl
        self.steps = 0
        self.hand_id, self.obj_id = m.body("hand").id, m.body("object").id
        self.hand_geom = hand.hand_geom_mask(m)
        self.obj_geom = hand.body_geom_mask(m, "object")
        self.obj_dof = m.jnt_dofadr[m.joint("object").id]
        self.z = arm_mod.ARM_JOINTS.index("arm_z")
        self.finger_act = np.array([m.actuator(f).id for f in FINGERS])
        self.thumb_act = m.actuator("thumb_fe").id
        self.bad_overflow = int(sum(int(getattr(mjw.OverflowType, k)) for k in _BAD_OVERFLOW))
        self.xfrc = np.zeros((dw.nworld, m.nbody, 6), np.float32)

    # ------------------------------------------------------------------ device I/O
    def _push_ctrl(self):
        self.dw.ctrl.assign(self.ctrl.astype(np.float32))

    def _step(self):
        self._push_ctrl()
        self.mjw.step(self.mw, self.dw)
        self.steps += 1

    def qpos(self):
        return self.dw.qpos.numpy().astype(np.float64)

    def rel_pos(self):
        """The object's centre of mass in the hand frame, per world (B x 3)."""
        xmat = self.dw.xmat.numpy()[:, self.hand_id].astype(np.float64)  # (B, 3, 3)
        d = (self.dw.xipos.numpy()[:, self.obj_id] - self.dw.xpos.numpy()[:, self.hand_id]).astype(np.float64)
        return np.einsum("bji,bj->bi", xmat, d)

    def _contacts(self):
        n = min(int(self.dw.nacon.numpy()[0]), self.dw.naconmax)
        geom = self.dw.contact.geom.numpy()[:n]
        g1, g2 = geom[:, 0], geom[:, 1]
        ok = (g1 >= 0) & (g2 >= 0)
        g1, g2 = np.where(ok, g1, 0), np.where(ok, g2, 0)
        ho = ok & hand.contact_mask(self.hand_geom, self.obj_geom, g1, g2)
        return ho, self.dw.contact.dist.numpy()[:n].astype(np.float64), self.dw.contact.worldid.numpy()[:n]

    def hand_object_contacts(self):
        ho, _, world = self._contacts()
        return np.bincount(world[ho], minlength=self.dw.nworld)

    # ------------------------------------------------------------------ honesty checks
    def check(self, alive):
        """The CPU monitor's checks, in its order, for the worlds in ``alive``: (failure, detail) arrays."""
        B = self.dw.nworld
        fail = np.array([""] * B, dtype=object)
        det = np.array([""] * B, dtype=object)
        qpos, qvel = self.dw.qpos.numpy(), self.dw.qvel.numpy()
        finite = np.isfinite(qpos).all(axis=1) & np.isfinite(qvel).all(axis=1)
        over = self.dw.overflow.numpy() & self.bad_overflow
        v = qvel[:, self.obj_dof:self.obj_dof + 3].astype(np.float64)
        speed = np.sqrt((v * v).sum(axis=1))
        ho, dist, world = self._contacts()
        pen = np.full(B, -np.inf)
        if ho.any():
            np.maximum.at(pen, world[ho], -dist[ho])
        touching = np.bincount(world[ho], minlength=B)
        upd = alive & (pen > self.max_pen)
        self.max_pen[upd] = pen[upd]
        for b in np.flatnonzero(alive):
            if not finite[b]:
                fail[b], det[b] = "unstable_simulation", "non-finite state"
            elif over[b]:
                names = [k for k in _BAD_OVERFLOW if over[b] & int(getattr(self.mjw.OverflowType, k))]
                fail[b], det[b] = "unstable_simulation", f"MJWarp overflow {'|'.join(names)}"
            elif speed[b] ** 2 > self.cfg.max_speed ** 2:
                fail[b] = sch.speed_failure(int(touching[b]))
                det[b] = f"object speed {speed[b]:.1f} m/s" + ("" if fail[b] == "unstable_simulation" else " out of the hand")
            elif self.max_pen[b] > self.cfg.penetration_tol:
                fail[b], det[b] = "penetration", f"hand-object penetration {1000 * self.max_pen[b]:.1f} mm"
        return fail, det

    # ------------------------------------------------------------------ the per-world episode state
    def finish(self, mask, why, why_detail=None, rises=None):
        """End the episode of the worlds in ``mask`` (and still alive) with failure ``why``."""
        mask = mask & self.alive
        self.failure[mask] = why
        self.detail[mask] = why_detail[mask] if why_detail is not None else ""
        self.lifted[mask] = self.is_lifted
        if rises is not None:
            self.rise[mask] = rises[mask]
        self.n_steps[mask] = self.steps
        self.alive = self.alive & ~mask

    def command(self, mask, q, qd=None):
        """Arm servo targets ``q`` (with feed-forward velocity ``qd``) for the worlds in ``mask``."""
        c = q if qd is None else q + self.kv_kp * qd
        self.ctrl[np.ix_(mask, self.arm.act)] = c[mask]

    def press(self, mask):
        """After the guard tripped: hold the pose but push down with the guard force only."""
        if mask.any():
            q = self.q_guard.copy()
            q[:, self.z] = self.qpos()[:, self.arm.qadr[self.z]] - self.arm_cfg.guard_force / self.arm.kp[self.z]
            self.command(mask, q)

    def obj_rise(self):
        return self.dw.xipos.numpy()[:, self.obj_id, 2].astype(np.float64) - self.obj_z0

    def dropped(self):
        return np.linalg.norm(self.rel_pos() - self.rel0, axis=1) > self.cfg.drop_distance

    def lift_failures(self, drop, r):
        """:func:`~dyngrasp.sim.episode.schedule.lift_failure` for the worlds in ``drop``."""
        never = np.array([sch.lift_failure(float(v)) == "not_lifted" for v in r])
        self.finish(drop & ~never, "dropped_during_lift", rises=r)
        self.finish(drop & never, "not_lifted", rises=r)

    def drops(self, mask, phase, why_detail=None):
        """End the worlds in ``mask`` whose object left the hand during ``phase``
        (:func:`~dyngrasp.sim.episode.schedule.drop_failure`)."""
        mask = mask & self.alive
        if not mask.any():
            return
        r = self.obj_rise()
        why = np.array([sch.drop_failure(phase, float(v)) for v in r], dtype=object)
        for reason in set(why[mask]):
            rises = r if phase.name in (sch.LIFT, sch.HOLD_LIFTED) else None  # as the CPU stepper reports them
            self.finish(mask & (why == reason), reason, why_detail, rises=rises)

    # ------------------------------------------------------------------ the actions of the phases
    def approach(self, s):
        moving = self.alive & ~self.stopped
        arm, arm_cfg = self.arm, self.arm_cfg
        if self.cfg.guarded and s > 0 and moving.any():
            force = self.dw.actuator_force.numpy()[:, arm.act[:3]].astype(np.float64)
            trip = moving & (np.linalg.norm(force, axis=1) > arm_cfg.guard_force)
            if trip.any():
                self.stopped[trip] = True
                self.q_guard[trip] = self.qpos()[trip][:, arm.qadr]
                self.press(trip)
            moving = moving & ~trip
        p, dp = arm_mod.min_jerk(s)
        dq = self.q_grasp - self.q_pre
        self.command(moving, self.q_pre + p * dq, dp / self.approach_s * dq)

    def close_fingers(self, s):
        p = arm_mod.min_jerk(s)[0]
        self.ctrl[np.ix_(self.alive, self.finger_act)] = (self.open_f + p * (self.close_f - self.open_f))[self.alive]

    def close_thumb(self, s):
        p = arm_mod.min_jerk(s)[0]
        self.ctrl[self.alive, self.thumb_act] = (self.open_t + p * (self.close_t - self.open_t))[self.alive]

    def lift(self, s):
        p, dp = arm_mod.min_jerk(s)
        self.command(self.alive, self.q_low + p * self.dq_lift, dp / self.lift_s * self.dq_lift)

    def run_phase(self, phase, each=None) -> bool:
        """Step ``phase`` in the worlds still alive; False when none is left."""
        if phase.sample:
            self.xfrc[:] = 0.0
            if phase.push >= 0:
                self.xfrc[self.alive, self.obj_id, :3] = self.forces[self.alive, phase.push]
            self.dw.xfrc_applied.assign(self.xfrc)
        for k in range(phase.steps):
            if each is not None:
                each(phase.fraction(k))
            if phase.guarded_press:
                self.press(self.alive & self.stopped)
            self._step()
            if sch.is_check_step(self.steps, phase, k):
                bad, why = self.check(self.alive)
                for reason in sch.CHECK_FAILURES:
                    self.finish(bad == reason, reason, why)
                self.drops(bad == sch.LEFT_HAND, phase, why)
                if not self.alive.any():
                    return False
            if phase.sample:
                self.samples.append(self.rel_pos())
            if self.cfg.early_exit and sch.is_drop_test_step(phase, k):
                self.drops(self.dropped(), phase)
                if not self.alive.any():
                    return False
        if self.cfg.early_exit and phase.drop_test_at_end:
            self.finish(self.dropped(), "dropped_during_push")
            if not self.alive.any():
                return False
        return True

    # ------------------------------------------------------------------ the episode
    def run(self, prep, forces, done, failure, detail, lifted, rise, x_cm2, n_steps, max_pen):
        """The schedule (:mod:`dyngrasp.sim.episode.schedule`) over the B worlds; ``alive`` masks those still
        running. The outcome arrays (``failure`` ... ``max_pen``) are filled in place."""
        cfg, arm = self.cfg, self.arm
        B = len(prep)
        self.failure, self.detail, self.lifted, self.rise, self.n_steps = failure, detail, lifted, rise, n_steps
        self.max_pen, self.forces = max_pen, forces
        self.alive, self.is_lifted = ~done, False
        self.kv_kp = arm.kv / arm.kp
        self.q_pre = np.stack([p.q_pre for p in prep])
        self.q_grasp = np.stack([p.q_grasp for p in prep])
        self.open_f = np.array([[p.open_ctrl[f] for f in FINGERS] for p in prep])
        self.close_f = np.array([[p.close_ctrl[f] for f in FINGERS] for p in prep])
        self.open_t = np.array([p.open_ctrl["thumb_fe"] for p in prep])
        self.close_t = np.array([p.close_ctrl["thumb_fe"] for p in prep])
        self.stopped = np.zeros(B, bool)
        self.q_guard = np.zeros((B, 6))
        self.obj_z0 = np.array([p.obj_z0 for p in prep])
        self.samples = []
        dt = self.m.opt.timestep

        self.approach_s = sch.approach_seconds(cfg, self.arm_cfg, arm_mod.segment_duration)
        each = {sch.APPROACH: self.approach, sch.CLOSE_FINGERS: self.close_fingers, sch.CLOSE_THUMB: self.close_thumb}
        for phase in sch.grasp_phases(cfg, dt, self.approach_s):
            if not self.run_phase(phase, each.get(phase.name)):
                return
        self.rel0 = self.rel_pos()
        if cfg.early_exit:
            self.finish(self.hand_object_contacts() == 0, "not_lifted")
            if not self.alive.any():
                return

        # lift straight up from where the arm holds the hand now
        self.q_low = self.ctrl[:, arm.act].copy()
        qz = self.qpos()[:, arm.qadr[self.z]]
        self.q_low[self.stopped] = self.q_guard[self.stopped]
        self.q_low[self.stopped, self.z] = qz[self.stopped]
        self.dq_lift = np.zeros_like(self.q_low)
        self.dq_lift[:, self.z] = cfg.lift_height
        self.lift_s = sch.lift_seconds(cfg, self.arm_cfg, arm_mod.segment_duration)
        for phase in sch.lift_phases(cfg, dt, self.lift_s):
            if not self.run_phase(phase, self.lift if phase.name == sch.LIFT else None):
                return
        r, drop = self.obj_rise(), self.dropped()
        held = np.array([sch.held_after_lift(float(r[b]), bool(drop[b]), cfg) for b in range(B)])
        self.lift_failures(~held, r)
        if not self.alive.any():
            return
        rise[self.alive] = r[self.alive]

        # pushes at the object's centre of mass; its position recorded in the wrist frame
        self.is_lifted = True
        for phase in sch.push_phases(cfg, dt):
            if not self.run_phase(phase):
                return
        self.finish(self.dropped(), "dropped_during_push")
        P = np.stack(self.samples, axis=1)  # (B, samples, 3) m
        outcome = np.array([""] * B, dtype=object)
        for b in np.flatnonzero(self.alive):
            x_cm2[b] = sch.position_variance_cm2(P[b])
            outcome[b] = sch.push_outcome(x_cm2[b])
        self.finish(outcome == "unstable_push", "unstable_push")
        self.finish(self.alive.copy(), "")
