"""Recording an episode: frames at the end of its phases and the pre-shaped hand at an action's pose (for
figures), and the object-hand contacts at the end of the hold after the lift (for Q1)."""
from __future__ import annotations

import mujoco
import numpy as np

from dyngrasp.sim import quality
from dyngrasp.sim.actions import wrist_pose
from dyngrasp.sim.episode.cpu import EpisodeConfig, preshape, run_episode
from dyngrasp.sim.render import ColorRenderer, free_camera
from dyngrasp.sim.scene import set_wrist_pose
from dyngrasp.sim.episode import schedule as sch


def record_frames(placed, action, rng, ep_cfg: EpisodeConfig, rnd=None, phases=None,
                  size=(240, 320), distance=0.35, azimuth=135.0, elevation=-15.0):
    """Run an episode and render one frame at the end of each phase. Returns (result, frames).

    ``placed``: a settled placement with ``scene``, ``state``, ``centroid`` and ``gesture``
    (:class:`dyngrasp.datasets.dataset.Placed`)."""
    phases = phases or (sch.APPROACH, sch.CLOSE_FINGERS, sch.CLOSE_THUMB, sch.LIFT, sch.HOLD_LIFTED, sch.PUSH)
    frames = {}
    last = {"phase": None}
    rr = ColorRenderer(placed.scene.model, *size)

    def grab(phase, m, d):
        target = d.body("object").xipos
        cam = free_camera(target + np.array([0, 0, 0.02]), distance, azimuth, elevation)
        frames[phase] = rr.render(d, cam)

    def recorder(phase, m, d):
        if phase != last["phase"]:
            last["phase"] = phase
        if phase in phases:
            last.setdefault("count", {}).setdefault(phase, 0)
            last["count"][phase] += 1
            # keep the latest frame of the phase (rendering every step would be slow)
            if last["count"][phase] % 10 == 0:
                grab(phase, m, d)

    try:
        r = run_episode(placed.scene, placed.state, placed.centroid, placed.gesture, action, rng,
                        ep_cfg, rnd, recorder=recorder)
    finally:
        rr.close()
    return r, frames


def render_action(placed, action, size=(360, 480), distance=0.32, azimuth=135.0,
                  elevation=-25.0) -> np.ndarray:
    """The hand pre-shaped at the grasp pose of ``action`` (before closing), drawn see-through,
    with the reference point ``grasp_center`` and its frame (red x, green y, blue z, 4 cm long)."""
    m = placed.scene.model
    d = mujoco.MjData(m)
    mujoco.mj_setState(m, d, placed.state, mujoco.mjtState.mjSTATE_PHYSICS)
    pos, quat = wrist_pose(placed.centroid, action)
    set_wrist_pose(m, d, pos, quat, teleport=True)
    preshape(m, d, placed.gesture)
    mujoco.mj_forward(m, d)
    length, width = float(m.vis.scale.framelength), float(m.vis.scale.framewidth)
    # the frame's drawn size is a visual setting (scaled by the model's mean body size): set for this
    # picture only, then restored
    m.vis.scale.framelength = 0.04 / max(float(m.stat.meansize), 1e-6)
    m.vis.scale.framewidth = 0.004 / max(float(m.stat.meansize), 1e-6)
    try:
        with ColorRenderer(m, *size) as rr:
            rr.option.sitegroup[:] = 0
            rr.option.sitegroup[3] = 1  # only the reference point grasp_center
            rr.option.frame = mujoco.mjtFrame.mjFRAME_SITE
            rr.option.flags[mujoco.mjtVisFlag.mjVIS_TRANSPARENT] = 1  # the site inside the hand shows
            cam = free_camera(placed.centroid + np.array([0, 0, 0.03]), distance, azimuth, elevation)
            return rr.render(d, cam)
    finally:
        m.vis.scale.framelength, m.vis.scale.framewidth = length, width


def action_pictures(placed, action, rng, ep_cfg: EpisodeConfig, size=(360, 480), distance=0.32,
                    elevation=-25.0) -> tuple[np.ndarray, np.ndarray | None, str]:
    """What an action means, in two pictures: the hand pre-shaped at its grasp pose
    (:func:`render_action`) and the same action executed up to the end of the closing, at its
    ``q``. Returns ``(pre-shape, closed, failure)``; ``closed`` is None where the episode ended
    before the closing did (``failure`` says why)."""
    pre = render_action(placed, action, size=size, distance=distance, elevation=elevation)
    res, frames = record_frames(placed, action, rng, ep_cfg, phases=(sch.CLOSE_THUMB,), size=size,
                                distance=distance, elevation=elevation)
    return pre, frames.get(sch.CLOSE_THUMB), res.failure


class Q1AfterLift:
    """Episode recorder: the object-hand contacts at the end of the hold after the lift."""

    def __init__(self, torque_scale: float):
        self.torque_scale = torque_scale
        self.contacts = (np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0))
        self.center = np.zeros(3)
        self.object_rotation = np.eye(3)  # object body frame (= its resting frame, yawed) in world

    def __call__(self, phase, m, d):
        if phase == sch.HOLD_LIFTED:
            self.contacts = quality.mujoco_contacts(m, d)
            self.center = d.body("object").xipos.copy()
            self.object_rotation = d.body("object").xmat.reshape(3, 3).copy()

    def resting_face_fraction(self, cos_min: float = 0.9) -> float:
        """Fraction of the contacts on the face the object rested on the table with: their
        inward normal, in the object's frame, points up (the dynamic grasp's scoop)."""
        n = self.contacts[1]
        if not len(n):
            return 0.0
        up = (n @ self.object_rotation)[:, 2]  # R^T n, z component
        return float(np.mean(up > cos_min))

    def q1(self) -> float:
        p, n, mu = self.contacts
        return quality.q1(p, n, mu, self.center, torque_scale=self.torque_scale) if len(p) else 0.0


class LastOnly:
    """Wraps a recorder so that it only sees the last step of each phase it asks for."""

    def __init__(self, rec, phase=sch.HOLD_LIFTED, every=10):
        self.rec, self.phase, self.every, self.k = rec, phase, every, 0

    def __call__(self, phase, m, d):
        if phase == self.phase:
            self.k += 1
            if self.k % self.every == 0:
                self.rec(phase, m, d)
