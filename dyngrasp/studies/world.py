"""The world stage: placing and settling objects, gesture tracking, perception accuracy.

Every random draw goes through a ``numpy.random.Generator`` seeded per sample
(``default_rng([seed, i])``), so sample ``i`` is the same however many samples
are drawn or in which order they are processed.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pandas as pd

from dyngrasp.sim import gestures, hand, objects, perception
from dyngrasp.infra.progress import bar as progress_bar
from dyngrasp.sim.scene import Scene, SceneConfig, build_scene, set_wrist_pose
from dyngrasp.sim.scene import random_placement
from dyngrasp.infra.rng import sample_rng
from dyngrasp.sim.scene import settle


def object_world_vertices(scene: Scene, data: mujoco.MjData) -> np.ndarray:
    """The object's surface vertices in the world frame at the current state."""
    b = data.body("object")
    R = b.xmat.reshape(3, 3)
    return scene.obj.mesh.vertices @ R.T + b.xpos


def true_pose(scene: Scene, data: mujoco.MjData) -> tuple[np.ndarray, float]:
    """Ground truth: centre of mass (world, m) and footprint long-axis yaw (rad)."""
    com = data.body("object").xipos.copy()
    yaw, _, _ = objects.min_area_rectangle(object_world_vertices(scene, data)[:, :2])
    return com, yaw


@dataclass
class GestureTracking:
    gesture: str
    q: float
    coordinate: str
    target: float
    reached: float

    @property
    def error(self) -> float:
        return self.reached - self.target


def gesture_tracking(qs=(0.0, 0.5, 1.0), seconds: float = 1.5,
                     config: SceneConfig | None = None) -> pd.DataFrame:
    """Free-air tracking of Table 1: target vs reached value of each coordinate."""
    scene = build_scene(None, config=config)
    m = scene.model
    rows = []
    for g in gestures.GESTURES:
        for q in qs:
            d = scene.new_data()
            set_wrist_pose(m, d, [0.0, 0.0, 0.25], teleport=True)
            hand.apply_controls(m, d, hand.gesture_controls(m, g, q))
            for _ in range(int(seconds / m.opt.timestep)):
                mujoco.mj_step(m, d)
            reached = hand.finger_angles(m, d)
            for c, t in gestures.joint_targets(g, q).items():
                rows.append(GestureTracking(g, q, c, t, reached[c]).__dict__ | {"error": reached[c] - t})
    return pd.DataFrame(rows)


def posed_hand(gesture: str, q: float, wrist_pos=(0.0, 0.0, 0.12), seconds: float = 1.5,
               config: SceneConfig | None = None) -> tuple[Scene, mujoco.MjData]:
    """A scene with the hand closed in ``gesture`` at ``q`` above the table (for figures)."""
    scene = build_scene(None, config=config)
    d = scene.new_data()
    set_wrist_pose(scene.model, d, wrist_pos, teleport=True)
    hand.apply_controls(scene.model, d, hand.gesture_controls(scene.model, gesture, q))
    for _ in range(int(seconds / scene.model.opt.timestep)):
        mujoco.mj_step(scene.model, d)
    return scene, d


def perception_trial(obj: objects.ObjectModel, xy, yaw: float, config: SceneConfig,
                     settle_s: float) -> dict:
    """Place ``obj``, let it settle, take a depth image and compare the estimate with the truth."""
    scene = build_scene(obj, pos_xy=xy, yaw=yaw, config=config)
    data = scene.new_data()
    settle(scene, data, settle_s)
    with perception.DepthCamera(scene) as cam:
        depth = cam.render(data)
    est = perception.estimate_pose(depth, config.camera)
    com, yaw_true = true_pose(scene, data)
    err = est.centroid - com
    sym = obj.yaw_symmetry
    phi_err = perception.angle_error(est.phi0, yaw_true, sym) if sym is not None else np.nan
    return {"name": obj.name, "kind": obj.kind, "yaw_symmetry": sym if sym is not None else np.nan,
            "x_true": com[0], "y_true": com[1], "z_true": com[2],
            "x_est": est.centroid[0], "y_est": est.centroid[1], "z_est": est.centroid[2],
            "err_xy_mm": 1000 * float(np.hypot(err[0], err[1])),
            "err_z_mm": 1000 * float(err[2]), "err_3d_mm": 1000 * float(np.linalg.norm(err)),
            "phi0_true": yaw_true, "phi0_est": est.phi0, "phi0_err_deg": float(np.rad2deg(phi_err)),
            "n_pixels": est.n_pixels}


def perception_accuracy(n: int, seed: int, config: SceneConfig, size_ranges, density,
                        workspace_half: float, settle_s: float, progress: bool = True) -> pd.DataFrame:
    """Perception errors on ``n`` random training objects (types cycled so all are covered)."""
    rows = []
    for i in progress_bar(range(n), desc="perception", progress=progress):
        rng = sample_rng(seed, i)
        kind = objects.TRAINING_TYPES[i % len(objects.TRAINING_TYPES)]
        obj = objects.random_training_object(rng, kind=kind, density=density, ranges=size_ranges,
                                             name=f"{kind}_{i}")
        xy, yaw = random_placement(rng, workspace_half)
        rows.append({"sample": i} | perception_trial(obj, xy, yaw, config, settle_s))
    return pd.DataFrame(rows)


def summarize_perception(df: pd.DataFrame) -> dict:
    """Summary statistics (mm, degrees) of :func:`perception_accuracy`'s table."""
    phi = df["phi0_err_deg"].dropna()
    per_kind = {}
    for kind, g in df.groupby("kind"):
        p = g["phi0_err_deg"].dropna()
        per_kind[kind] = {"n": int(len(g)), "xy_mean_mm": float(g["err_xy_mm"].mean()),
                          "z_mean_abs_mm": float(g["err_z_mm"].abs().mean()),
                          "phi0_mean_deg": float(p.mean()) if len(p) else None,
                          "phi0_n": int(len(p))}
    return {
        "n_objects": int(len(df)),
        "centroid_xy_err_mm_mean": float(df["err_xy_mm"].mean()),
        "centroid_xy_err_mm_p95": float(df["err_xy_mm"].quantile(0.95)),
        "centroid_xy_err_mm_max": float(df["err_xy_mm"].max()),
        "centroid_3d_err_mm_mean": float(df["err_3d_mm"].mean()),
        "centroid_3d_err_mm_p95": float(df["err_3d_mm"].quantile(0.95)),
        "phi0_err_deg_mean": float(phi.mean()) if len(phi) else None,
        "phi0_err_deg_p95": float(phi.quantile(0.95)) if len(phi) else None,
        "phi0_err_deg_max": float(phi.max()) if len(phi) else None,
        "phi0_n_defined": int(len(phi)),
        "phi0_n_round_footprint": int(df["phi0_err_deg"].isna().sum()),
        "per_kind": per_kind,
    }
