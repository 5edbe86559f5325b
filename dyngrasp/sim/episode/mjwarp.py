"""Batched grasp episodes on MuJoCo Warp (the optional ``gpu`` extra): many grasps of one scene at once.

:func:`run_batch` simulates the episodes of :func:`dyngrasp.sim.episode.cpu.run_episode` for ``B`` grasp
actions on one settled scene as ``B`` worlds of one MJWarp model, on a GPU when Warp sees one and
on Warp's CPU device otherwise (slow: for tests and the equivalence check). Everything that is not
physics is the CPU episode's own code: the action's wrist pose, the pre-grasp collision check and
the pre-shape (on a MuJoCo ``MjData``), the push forces drawn from each grasp's generator in the
same order, the randomisation (:func:`dyngrasp.sim.episode.cpu.randomized_fields`, as per-world model
fields), the arm's servo commands and its guarded descent (:class:`dyngrasp.sim.arm.Arm`), the phase
schedule and its step counts, and the honesty checks (non-finite state, MJWarp's overflow flags in
place of MuJoCo's warnings, an exploding object speed, hand-object penetration), every
:data:`~dyngrasp.sim.episode.cpu.CHECK_EVERY` steps as on the CPU. A world whose outcome is certain leaves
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

import os
import time
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np

from dyngrasp.sim import arm as arm_mod
from dyngrasp.sim import gestures, hand
from dyngrasp.sim.episode.cpu import (CHECK_EVERY, EpisodeConfig, EpisodeResult, Randomization,
    SUCCESS_VARIANCE_CM2, draw_push_forces, is_hand_body, preshape, pregrasp_collides, quality_from_variance,
    randomized_fields)
from dyngrasp.sim.actions import check_action, wrist_pose
from dyngrasp.sim.scene import set_wrist_pose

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


class _Prepared:
    """One world's start: what the CPU episode does before its first step."""

    def __init__(self, scene, initial_state, centroid, gesture, a, rng, cfg: EpisodeConfig):
        m = scene.model
        d = mujoco.MjData(m)
        mujoco.mj_setState(m, d, initial_state, mujoco.mjtState.mjSTATE_PHYSICS)
        mujoco.mj_forward(m, d)
        self.forces = draw_push_forces(rng, cfg)  # first, from the grasp's generator, as run_episode
        self.obj_z0 = float(d.body("object").xipos[2])
        pos, quat = wrist_pose(centroid, a)
        pre = pos + np.array([0.0, 0.0, cfg.pregrasp_height])
        self.infeasible = pregrasp_collides(scene, d, pre, quat, gesture)
        mujoco.mj_setState(m, d, initial_state, mujoco.mjtState.mjSTATE_PHYSICS)
        set_wrist_pose(m, d, pre, quat, teleport=True)
        preshape(m, d, gesture)
        mujoco.mj_forward(m, d)
        self.qpos, self.qvel, self.act, self.ctrl = d.qpos.copy(), d.qvel.copy(), d.act.copy(), d.ctrl.copy()
        self.q_pre, self.q_grasp = arm_mod.joint_values(pre, quat), arm_mod.joint_values(pos, quat)
        self.open_ctrl = hand.gesture_controls(m, gesture, 0.0)
        self.close_ctrl = hand.gesture_controls(m, gesture, float(a[6]))
        self.data = d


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
    if abs(m.opt.timestep - cfg.timestep) > 1e-12:
        m.opt.timestep = cfg.timestep
    dt = m.opt.timestep
    prep = [_Prepared(scene, initial_state, centroid, gesture, a, r, cfg) for a, r in zip(acts, rngs)]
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
        dw.qpos.assign(np.stack([p.qpos for p in prep]).astype(np.float32))
        dw.qvel.assign(np.stack([p.qvel for p in prep]).astype(np.float32))
        if m.na:
            dw.act.assign(np.stack([p.act for p in prep]).astype(np.float32))
        ctrl = np.stack([p.ctrl for p in prep])  # (B, nu), float64 here, float32 on the device
        ep = _Episode(m, mw, dw, mjw, wp, scene.config.arm, cfg, ctrl)
        ep.run(prep, forces, done, failure, detail, lifted, rise, x_cm2, n_steps, max_pen)
    return _results(prep, failure, detail, lifted, rise, x_cm2, n_steps, max_pen, dt, t_wall)


def _results(prep, failure, detail, lifted, rise, x_cm2, n_steps, max_pen, dt, t_wall) -> list[EpisodeResult]:
    wall = (time.perf_counter() - t_wall) / len(prep)
    out = []
    for b, p in enumerate(prep):
        f = str(failure[b])
        x = float(x_cm2[b])
        Q = quality_from_variance(x) if (not f or f == "unstable_push") else -1.0
        out.append(EpisodeResult(Q=Q, success=not f, x_cm2=x, lifted=bool(lifted[b]), lift_rise_m=float(rise[b]),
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
        hand_body = np.array([is_hand_body(m, b) for b in range(m.nbody)])
        self.hand_geom = hand_body[m.geom_bodyid]
        self.obj_geom = m.geom_bodyid == self.obj_id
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
        ho = ok & ((self.hand_geom[g1] & self.obj_geom[g2]) | (self.hand_geom[g2] & self.obj_geom[g1]))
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
        upd = alive & (pen > self.max_pen)
        self.max_pen[upd] = pen[upd]
        for b in np.flatnonzero(alive):
            if not finite[b]:
                fail[b], det[b] = "unstable_simulation", "non-finite state"
            elif over[b]:
                names = [k for k in _BAD_OVERFLOW if over[b] & int(getattr(self.mjw.OverflowType, k))]
                fail[b], det[b] = "unstable_simulation", f"MJWarp overflow {'|'.join(names)}"
            elif speed[b] ** 2 > self.cfg.max_speed ** 2:
                fail[b], det[b] = "unstable_simulation", f"object speed {speed[b]:.1f} m/s"
            elif self.max_pen[b] > self.cfg.penetration_tol:
                fail[b], det[b] = "penetration", f"hand-object penetration {1000 * self.max_pen[b]:.1f} mm"
        return fail, det

    # ------------------------------------------------------------------ the phases
    def run(self, prep, forces, done, failure, detail, lifted, rise, x_cm2, n_steps, max_pen):
        cfg, arm, arm_cfg = self.cfg, self.arm, self.arm_cfg
        self.max_pen = max_pen
        B = len(prep)
        alive = ~done
        dt = self.m.opt.timestep
        n = lambda seconds: max(1, int(round(seconds / dt)))  # noqa: E731
        kv_kp = arm.kv / arm.kp

        def finish(mask, why, why_detail=None, is_lifted=False, rises=None):
            nonlocal alive
            mask = mask & alive
            failure[mask] = why
            detail[mask] = why_detail[mask] if why_detail is not None else ""
            lifted[mask] = is_lifted
            if rises is not None:
                rise[mask] = rises[mask]
            n_steps[mask] = self.steps
            alive = alive & ~mask

        def checked(k, nk, always_last=True):
            """Check on the CPU episode's steps; True if any world is still alive."""
            if self.steps % CHECK_EVERY == 0 or (always_last and k == nk - 1):
                bad, why = self.check(alive)
                for reason in ("unstable_simulation", "penetration"):
                    finish(bad == reason, reason, why)
            return alive.any()

        q_pre = np.stack([p.q_pre for p in prep])
        q_grasp = np.stack([p.q_grasp for p in prep])
        open_f = np.array([[p.open_ctrl[f] for f in FINGERS] for p in prep])
        close_f = np.array([[p.close_ctrl[f] for f in FINGERS] for p in prep])
        open_t = np.array([p.open_ctrl["thumb_fe"] for p in prep])
        close_t = np.array([p.close_ctrl["thumb_fe"] for p in prep])
        stopped = np.zeros(B, bool)
        q_guard = np.zeros((B, 6))

        def command(mask, q, qd=None):
            c = q if qd is None else q + kv_kp * qd
            self.ctrl[np.ix_(mask, arm.act)] = c[mask]

        def press(mask):
            if mask.any():
                q = q_guard.copy()
                q[:, self.z] = self.qpos()[:, arm.qadr[self.z]] - arm_cfg.guard_force / arm.kp[self.z]
                command(mask, q)

        approach_s = max(cfg.approach_s, arm_mod.segment_duration(cfg.pregrasp_height, arm_cfg))
        dq_app = q_grasp - q_pre

        def approach(s):
            moving = alive & ~stopped
            if cfg.guarded and s > 0 and moving.any():
                force = self.dw.actuator_force.numpy()[:, arm.act[:3]].astype(np.float64)
                trip = moving & (np.linalg.norm(force, axis=1) > arm_cfg.guard_force)
                if trip.any():
                    stopped[trip] = True
                    q_guard[trip] = self.qpos()[trip][:, arm.qadr]
                    press(trip)
                moving = moving & ~trip
            p, dp = arm_mod.min_jerk(s)
            command(moving, q_pre + p * dq_app, dp / approach_s * dq_app)

        def close_fingers(s):
            p = arm_mod.min_jerk(s)[0]
            self.ctrl[np.ix_(alive, self.finger_act)] = (open_f + p * (close_f - open_f))[alive]

        def close_thumb(s):
            p = arm_mod.min_jerk(s)[0]
            self.ctrl[alive, self.thumb_act] = (open_t + p * (close_t - open_t))[alive]

        for seconds, each in ((approach_s, approach), (cfg.settle_after_approach_s, None),
                              (cfg.close_fingers_s, close_fingers), (cfg.close_thumb_s, close_thumb),
                              (cfg.hold_s, None)):
            nk = n(seconds)
            for k in range(nk):
                if each is not None:
                    each(k / max(nk - 1, 1))
                press(alive & stopped)
                self._step()
                if not checked(k, nk):
                    return
        rel0 = self.rel_pos()
        if cfg.early_exit:
            finish(self.hand_object_contacts() == 0, "not_lifted")
            if not alive.any():
                return

        # lift straight up from where the arm holds the hand now
        q_low = self.ctrl[:, arm.act].copy()
        qz = self.qpos()[:, arm.qadr[self.z]]
        q_low[stopped] = q_guard[stopped]
        q_low[stopped, self.z] = qz[stopped]
        dq_lift = np.zeros_like(q_low)
        dq_lift[:, self.z] = cfg.lift_height
        lift_s = max(cfg.lift_s, arm_mod.segment_duration(cfg.lift_height, arm_cfg))
        obj_z0 = np.array([p.obj_z0 for p in prep])

        def obj_rise():
            return self.dw.xipos.numpy()[:, self.obj_id, 2].astype(np.float64) - obj_z0

        def dropped():
            return np.linalg.norm(self.rel_pos() - rel0, axis=1) > cfg.drop_distance

        nl = n(lift_s)
        for k in range(nl):
            p, dp = arm_mod.min_jerk(k / max(nl - 1, 1))
            command(alive, q_low + p * dq_lift, dp / lift_s * dq_lift)
            self._step()
            if not checked(k, nl, always_last=False):
                return
            if cfg.early_exit and k % 25 == 0:
                drop, r = dropped(), obj_rise()
                finish(drop & (r > 0.02), "dropped_during_lift", rises=r)
                finish(drop, "not_lifted", rises=r)
                if not alive.any():
                    return
        nh = n(cfg.hold_after_lift_s)
        for k in range(nh):
            self._step()
            if not checked(k, nh):
                return
        r = obj_rise()
        bad = (r < cfg.lifted_min_rise) | dropped()
        finish(bad & (r < 0.02), "not_lifted", rises=r)
        finish(bad, "dropped_during_lift", rises=r)
        if not alive.any():
            return
        rise[alive] = r[alive]

        # pushes at the object's centre of mass; its position recorded in the wrist frame
        samples = []
        for j in range(cfg.n_pushes):
            for seconds, push in ((cfg.push_s, True), (cfg.rest_between_pushes_s, False)):
                self.xfrc[:] = 0.0
                if push:
                    self.xfrc[alive, self.obj_id, :3] = forces[alive, j]
                self.dw.xfrc_applied.assign(self.xfrc)
                for _ in range(n(seconds)):
                    self._step()
                    if self.steps % CHECK_EVERY == 0:
                        bad, why = self.check(alive)
                        for reason in ("unstable_simulation", "penetration"):
                            finish(bad == reason, reason, why, is_lifted=True)
                        if not alive.any():
                            return
                    samples.append(self.rel_pos())
                if cfg.early_exit:
                    finish(dropped(), "dropped_during_push", is_lifted=True)
                    if not alive.any():
                        return
        finish(dropped(), "dropped_during_push", is_lifted=True)
        P = np.stack(samples, axis=1) * 100.0  # (B, samples, 3) cm
        for b in np.flatnonzero(alive):
            x_cm2[b] = float(np.trace(np.cov(P[b].T)))
        ok = alive.copy()
        unstable = ok & (x_cm2 >= SUCCESS_VARIANCE_CM2)
        finish(unstable, "unstable_push", is_lifted=True)
        finish(ok, "", is_lifted=True)


# --------------------------------------------------------------------------- datasets

def object_rows(cfg, i: int, device: str | None = None) -> list[dict]:
    """The rows of object ``i`` of a grasp set, its grasps simulated as one MJWarp batch: the
    same objects, placements, images, actions, randomisations and push forces as
    :func:`dyngrasp.datasets.dataset.object_rows_uniform` (module level: executors pickle it)."""
    from dyngrasp.datasets.dataset import grasp_row, object_record, physics_state, place_sample

    if cfg.kind != "grasp":
        raise ValueError("the MJWarp backend simulates grasp sets (a gesture set has no episodes)")
    ps = place_sample(cfg, i)
    base = object_record(ps.obj, i, ps.label, ps.data, ps.pooled, ps.canonical, ps.est, ps.sigma, cfg.seed)
    draws = []
    for j in range(cfg.grasps_per_object):
        g_rng = np.random.default_rng([cfg.seed, i, j + 1])
        phi0 = 0.0 if ps.est is None else ps.est.phi0
        action = cfg.action_space.sample(g_rng, phi0)
        draws.append((g_rng, phi0, action, Randomization.draw(g_rng, cfg.randomization)))
    if ps.est is None:
        res = [{"Q": -1.0, "success": False, "x_cm2": np.inf, "lifted": False, "lift_rise_m": 0.0,
                "failure": "perception_failed", "sim_time_s": 0.0, "wall_time_s": 0.0, "n_steps": 0,
                "max_penetration_m": 0.0, "detail": "", "push_forces": []}] * len(draws)
    else:
        state = physics_state(ps.scene, ps.data)
        res = [r.as_row() for r in run_batch(ps.scene, state, ps.est.centroid, ps.label, [d[2] for d in draws],
                                             [d[0] for d in draws], cfg.episode, [d[3] for d in draws],
                                             device=device)]
    return [grasp_row(i * cfg.grasps_per_object + j, j, base, d[2], d[1], d[3], r)
            for j, (d, r) in enumerate(zip(draws, res))]


def generate(cfg, out: str | Path, progress: bool = True) -> dict:
    """Generate (or resume) the grasp set ``cfg`` into ``out`` with MJWarp, in this process (one
    device); returns the manifest. The folder's hash records ``backend = "mjwarp"``."""
    from dyngrasp.datasets.dataset import generate as generate_dataset

    os.environ.setdefault("MUJOCO_GL", "egl")
    return generate_dataset(replace(cfg, backend="mjwarp"), out, progress=progress, object_rows=object_rows)
