"""Network inputs from dataset rows: the pooled depth image or the canonical view, and the action vector."""
from __future__ import annotations

import numpy as np
import pandas as pd
from dyngrasp.sim.gestures import GESTURES
from dyngrasp.learn import nets
from dyngrasp.sim import perception


def depth_images(df: pd.DataFrame) -> np.ndarray:
    """The pooled depth images of a dataset frame as an array (n, 24, 32) float32 [m]."""
    return np.stack([np.frombuffer(b, np.float32).reshape(perception.POOLED_SHAPE) for b in df["depth"]])


def canonical_maps(df: pd.DataFrame) -> np.ndarray:
    """The stored canonical height maps of a dataset frame (n, 72, 96) float32 [m]."""
    return np.stack([np.frombuffer(b, np.float32).reshape(perception.CANONICAL_SHAPE) for b in df["canonical"]])


def network_images(df: pd.DataFrame, view_cell_m: float) -> np.ndarray:
    """The networks' 32 x 24 input images of a dataset frame (n, 24, 32) float32.

    ``view_cell_m`` 0: the pooled world-frame depth image [m] (the paper's input); otherwise
    the canonical height map [m] at that cell size (:func:`dyngrasp.sim.perception.canonical_view`).
    Rows of one object share an image, so each is decoded once.
    """
    if not view_cell_m:
        return depth_images(df)
    codes, uniq = pd.factorize(df["canonical"])
    views = perception.canonical_view(np.stack([np.frombuffer(b, np.float32).reshape(perception.CANONICAL_SHAPE)
                                                for b in uniq]), view_cell_m) if len(uniq) else \
        np.zeros((0,) + perception.POOLED_SHAPE, np.float32)
    return np.ascontiguousarray(views[codes])


GRASP_ACTION_COLUMNS = ("x", "y", "z", "psi", "theta", "phi", "dphi", "q")


def gesture_arrays(df: pd.DataFrame, view_cell_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(images (N, 24, 32) float32, gesture class (N,) int64) from a gesture dataset frame;
    ``view_cell_m`` picks the image (:func:`dyngrasp.datasets.dataset.network_images`)."""

    cls = df["gesture"].map({g: i for i, g in enumerate(GESTURES)})
    if cls.isna().any():
        raise ValueError(f"unknown gesture labels: {sorted(set(df['gesture'][cls.isna()]))}")
    return network_images(df, view_cell_m), cls.to_numpy(np.int64)


def grasp_arrays(df: pd.DataFrame, view_cell_m: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(images, actions (N, 7) float32, gesture class (N,), success (N,) int64) from grasp rows.

    Actions are the networks' (:func:`dyngrasp.learn.nets.action_input`): yaw relative to phi0 and,
    with a canonical view, (x, y) in the canonical frame. The phi0 an action was sampled about
    is ``phi - dphi`` (0 where perception failed)."""
    images, g = gesture_arrays(df, view_cell_m)
    absolute = df[["x", "y", "z", "psi", "theta", "phi", "q"]].to_numpy(np.float64)
    phi0 = (df["phi"] - df["dphi"]).to_numpy(np.float64)
    actions = nets.action_input(absolute, phi0, canonical=bool(view_cell_m))
    return images, actions, g, df["success"].to_numpy(np.int64)
