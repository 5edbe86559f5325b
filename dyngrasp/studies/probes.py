"""Targeted episode experiments for the data notebook: the Figure 4E heat map, thin cards,
and frame recordings of a grasp through its phases.

All draws are seeded per trial (``default_rng([seed, cell, trial])``), so results do not
depend on the number of workers.
"""
from __future__ import annotations


import numpy as np
import pandas as pd

from dyngrasp.sim import objects
from dyngrasp.datasets.dataset import GenConfig, settled_scene
from dyngrasp.sim.episode.cpu import Randomization, run_episode
from dyngrasp.infra.metrics import wilson_interval
from dyngrasp.infra.parallel import pmap
from dyngrasp.infra.rng import stream
from dyngrasp.sim.perception import DepthCamera, estimate_pose
from dyngrasp.sim.scene import random_placement
from dyngrasp.datasets.dataset import place
from dyngrasp.sim.episode.recorders import record_frames

HEATMAP_PRISM = {"side": 0.05, "length": 0.10}  # the heat map's triangular prism [m]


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


def heatmap_near_far(cells: pd.DataFrame, radius_m: float = 0.01) -> dict:
    """The heat map's trials pooled into the cells within ``radius_m`` of the perceived centroid and
    those beyond: successes, trials, rate and 95 % Wilson interval of each (``cells``: one row per
    cell with ``x_m``, ``y_m``, ``successes``, ``trials``). Whether the best grasps lie away from the
    centroid is a comparison of these two pools, not of one cell that ties with many others."""
    if not radius_m > 0:
        raise ValueError(f"radius_m must be positive, got {radius_m}")
    near = np.hypot(cells.x_m, cells.y_m) <= radius_m + 1e-9
    out = {"radius_m": radius_m}
    for name, part in (("near", cells[near]), ("far", cells[~near])):
        k, n = int(part.successes.sum()), int(part.trials.sum())
        out[name] = {"cells": int(len(part)), "successes": k, "trials": n,
                     "rate": k / n if n else float("nan"), "ci95": list(wilson_interval(k, n)) if n else None}
    return out


def near_far_sentence(summary: dict) -> str:
    """Where the heat map's grasps succeed more often (:func:`heatmap_near_far`), in words: away from
    the centroid or near it where the two pools' intervals are apart, else that they overlap."""
    near, far = summary["near"], summary["far"]
    if not (near["ci95"] and far["ci95"]):
        return "one of the two pools has no trials"
    r = f"{100 * summary['radius_m']:g} cm"
    if far["ci95"][0] > near["ci95"][1]:
        return f"grasps more than {r} from the centroid succeed more often, the intervals apart"
    if far["ci95"][1] < near["ci95"][0]:
        return f"grasps within {r} of the centroid succeed more often, the intervals apart"
    return "the two intervals overlap: the grid does not separate them"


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


def replay_card_trial(cfg: GenConfig, i: int, seed: int, **frame_kw):
    """Re-run card trial ``i`` exactly (same draws) while recording frames."""
    rng, _, _, _, p, u, rnd = _card_setup(cfg, i, seed)
    return record_frames(p, u, rng, cfg.episode, rnd, **frame_kw)


