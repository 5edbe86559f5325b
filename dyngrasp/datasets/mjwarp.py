"""Grasp datasets simulated on MuJoCo Warp (the optional ``gpu`` extra): the same objects, placements,
images, actions, randomisations and push forces as the CPU rows of :mod:`dyngrasp.datasets.dataset`, one
object's grasps per batch of :func:`dyngrasp.sim.episode.mjwarp.run_batch`. The folder's hash records
``backend = "mjwarp"``, so MJWarp and CPU shards never mix."""
from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

from dyngrasp.datasets.dataset import (generate as generate_dataset, grasp_draws, grasp_row, object_record,
                                       perception_failed_row, physics_state, place_sample)
from dyngrasp.sim.episode.mjwarp import run_batch


def object_rows(cfg, i: int, device: str | None = None) -> list[dict]:
    """The rows of object ``i`` of a grasp set, its grasps simulated as one MJWarp batch (module level:
    executors pickle it)."""
    if cfg.kind != "grasp":
        raise ValueError("the MJWarp backend simulates grasp sets (a gesture set has no episodes)")
    ps = place_sample(cfg, i)
    base = object_record(ps.obj, i, ps.label, ps.data, ps.pooled, ps.canonical, ps.est, ps.sigma, cfg.seed)
    draws = grasp_draws(cfg, i, ps.est)
    if ps.est is None:
        res = [perception_failed_row() for _ in draws]
    else:
        state = physics_state(ps.scene, ps.data)
        res = [r.as_row() for r in run_batch(ps.scene, state, ps.est.centroid, ps.label, [g.action for g in draws],
                                             [g.rng for g in draws], cfg.episode, [g.randomization for g in draws],
                                             device=device)]
    return [grasp_row(i * cfg.grasps_per_object + j, j, base, g.action, g.phi0, g.randomization, r)
            for j, (g, r) in enumerate(zip(draws, res))]


def generate(cfg, out: str | Path, progress: bool = True) -> dict:
    """Generate (or resume) the grasp set ``cfg`` into ``out`` with MJWarp, in this process (one
    device); returns the manifest."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    return generate_dataset(replace(cfg, backend="mjwarp"), out, progress=progress, object_rows=object_rows)
