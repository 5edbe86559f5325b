"""Targeted episode experiments for the data notebook: the Figure 4E heat map, thin cards,
and frame recordings of a grasp through its phases.

All draws are seeded per trial (``default_rng([seed, cell, trial])``), so results do not
depend on the number of workers.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pandas as pd

from dyngrasp.sim import objects
from dyngrasp.datasets.dataset import GenConfig, physics_state, settled_scene
from dyngrasp.sim.gestures import gesture_label
from dyngrasp.sim.episode.cpu import EpisodeConfig, Randomization, run_episode
from dyngrasp.infra.parallel import pmap
from dyngrasp.infra.rng import stream
from dyngrasp.sim.perception import DepthCamera, estimate_pose
from dyngrasp.sim.render import ColorRenderer, free_camera
from dyngrasp.sim.scene import random_placement

HEATMAP_PRISM = {"side": 0.05, "length": 0.10}  # the heat map's triangular prism [m]


@dataclass(frozen=True)
class Placed:
    scene: object
    state: np.ndarray
    centroid: np.ndarray
    phi0: float
    gesture: str


def place(obj, xy, yaw, cfg: GenConfig) -> Placed:
    """Build, settle and perceive one object placement (no depth noise)."""
    sc, d = settled_scene(obj, xy, yaw, cfg)
    with DepthCamera(sc) as cam:
        est = estimate_pose(cam.render(d), sc.config.camera)
    return Placed(sc, physics_state(sc, d), est.centroid, est.phi0, gesture_label(obj.extents))


def heatmap_prism(phi0: float = 0.5) -> tuple[objects.ObjectModel, float]:
    """The heat map's prism lying on a rectangular face, and the yaw giving it ``phi0``."""
    rng = np.random.default_rng(0)
    while True:  # draw resting poses until it lies on a rectangular face
        obj = objects.make_shape("prism", HEATMAP_PRISM, rng, density=600.0, name="prism")
        if obj.yaw_symmetry == np.pi:
            break
    return obj, phi0 - obj.long_axis_yaw


def heatmap_prism_outline(cfg: GenConfig, phi0: float = 0.5) -> dict:
    """Where the heat map's prism lies, in the heat map's frame (world axes, metres, relative
    to the perceived centroid): the outline of the face it rests on and of its top ridge."""
    from scipy.spatial import ConvexHull

    obj, yaw = heatmap_prism(phi0)
    sc, d = settled_scene(obj, (0.0, 0.0), yaw, cfg)
    with DepthCamera(sc) as cam:
        est = estimate_pose(cam.render(d), sc.config.camera)
    b = d.body("object")
    v = np.asarray(obj.mesh.vertices) @ np.asarray(b.xmat).reshape(3, 3).T + np.asarray(b.xpos)
    low = v[v[:, 2] < v[:, 2].min() + 1e-3][:, :2]
    hull = low[ConvexHull(low).vertices] if len(low) >= 3 else low
    top = v[v[:, 2] > v[:, 2].max() - 1e-3][:, :2]
    c = np.asarray(est.centroid[:2])
    return {"resting_face_xy_m": (hull - c).tolist(), "ridge_xy_m": (top - c).tolist(),
            "true_centroid_xy_m": (np.asarray(d.body("object").xipos[:2]) - c).tolist(),
            "phi0": float(est.phi0), "side_m": HEATMAP_PRISM["side"], "length_m": HEATMAP_PRISM["length"]}


def _heat_cell(args):
    cfg, cell, x, y, trials, seed, fixed = args
    obj, yaw = heatmap_prism(fixed["phi0"])
    p = place(obj, (0.0, 0.0), yaw, cfg)
    out = []
    for t in range(trials):
        rng = stream(seed, cell, t)
        rnd = Randomization.draw(rng, cfg.randomization)
        u = [x, y, fixed["z"], fixed["psi"], fixed["theta"], fixed["phi"], fixed["q"]]
        r = run_episode(p.scene, p.state, p.centroid, p.gesture, u, rng, cfg.episode, rnd)
        out.append({"cell": cell, "x": x, "y": y, "trial": t, "success": r.success, "Q": r.Q,
                    "failure": r.failure, "lifted": r.lifted})
    return out


def heatmap(cfg: GenConfig, step: float, trials: int, seed: int, n_workers: int = 0,
            half: float = 0.03, z: float = -0.008, psi: float = 0.0, theta: float = 0.3,
            phi: float = 0.5, phi0: float = 0.5, q: float = 0.8, progress: bool = True) -> pd.DataFrame:
    """Success rate over an x-y grid around the prism's perceived centroid (paper Figure 4E)."""
    n = int(round(2 * half / step)) + 1
    xs = np.linspace(-half, half, n)
    fixed = {"z": z, "psi": psi, "theta": theta, "phi": phi, "q": q, "phi0": phi0}
    jobs = [(cfg, k, float(xs[ix]), float(xs[iy]), trials, seed, fixed)
            for k, (iy, ix) in enumerate((iy, ix) for iy in range(n) for ix in range(n))]
    rows = [r for cell in pmap(_heat_cell, jobs, n_workers, desc="heat map", progress=progress) for r in cell]
    return pd.DataFrame(rows)


CARD_SIZES = {"length": (0.05, 0.09), "width": (0.03, 0.06), "thickness": (0.001, 0.002)}


def _card_setup(cfg: GenConfig, i: int, seed: int):
    """The draws of card trial ``i``: card, placement, action, randomisation (and the rng
    that goes on to draw the pushes)."""
    rng = stream(seed, i)
    params = objects.sample_params("card", rng, {"card": CARD_SIZES})
    obj = objects.make_shape("card", params, rng, density=float(rng.uniform(700, 1200)), name=f"card_{i}")
    xy, yaw = random_placement(rng, cfg.workspace_half)
    p = place(obj, xy, yaw, cfg)
    u = cfg.action_space.sample(rng, p.phi0)
    rnd = Randomization.draw(rng, cfg.randomization)
    return rng, params, xy, yaw, p, u, rnd


def _card_trial(args):
    cfg, i, seed = args
    rng, params, xy, yaw, p, u, rnd = _card_setup(cfg, i, seed)
    r = run_episode(p.scene, p.state, p.centroid, p.gesture, u, rng, cfg.episode, rnd)
    return {"trial": i, **params, "gesture": p.gesture, "x": u[0], "y": u[1], "z": u[2], "psi": u[3],
            "theta": u[4], "dphi": u[5] - p.phi0, "q": u[6], "lifted": bool(r.lift_rise_m > cfg.episode.lifted_min_rise),
            "success": r.success, "Q": r.Q, "failure": r.failure, "rise_m": r.lift_rise_m,
            "xy_x": xy[0], "xy_y": xy[1], "yaw": yaw}


def card_trials(cfg: GenConfig, n: int, seed: int, n_workers: int = 0, progress: bool = True) -> pd.DataFrame:
    """Sampled actions (the paper's distribution) on random 1-2 mm cards."""
    return pd.DataFrame(pmap(_card_trial, [(cfg, i, seed) for i in range(n)], n_workers,
                             desc="cards", progress=progress))


def record_frames(placed: Placed, action, rng, ep_cfg: EpisodeConfig, rnd=None, phases=None,
                  size=(240, 320), distance=0.35, azimuth=135.0, elevation=-15.0):
    """Run an episode and render one frame at the end of each phase. Returns (result, frames)."""
    phases = phases or ("approach", "close_fingers", "close_thumb", "lift", "hold_lifted", "push")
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


def replay_card_trial(cfg: GenConfig, i: int, seed: int, **frame_kw):
    """Re-run card trial ``i`` exactly (same draws) while recording frames."""
    rng, _, _, _, p, u, rnd = _card_setup(cfg, i, seed)
    return record_frames(p, u, rng, cfg.episode, rnd, **frame_kw)


def render_action(placed: Placed, action, size=(360, 480), distance=0.32, azimuth=135.0,
                  elevation=-25.0) -> np.ndarray:
    """The hand pre-shaped at the grasp pose of ``action`` (before closing), with the
    reference point ``grasp_center`` and the hand frame drawn."""
    from dyngrasp.sim.episode.cpu import preshape
    from dyngrasp.sim.actions import wrist_pose
    from dyngrasp.sim.scene import set_wrist_pose

    m = placed.scene.model
    d = mujoco.MjData(m)
    mujoco.mj_setState(m, d, placed.state, mujoco.mjtState.mjSTATE_PHYSICS)
    pos, quat = wrist_pose(placed.centroid, action)
    set_wrist_pose(m, d, pos, quat, teleport=True)
    preshape(m, d, placed.gesture)
    mujoco.mj_forward(m, d)
    with ColorRenderer(m, *size) as rr:
        rr.option.sitegroup[:] = 0
        rr.option.sitegroup[3] = 1  # only the reference point grasp_center
        rr.option.frame = mujoco.mjtFrame.mjFRAME_SITE
        cam = free_camera(placed.centroid + np.array([0, 0, 0.03]), distance, azimuth, elevation)
        return rr.render(d, cam)
