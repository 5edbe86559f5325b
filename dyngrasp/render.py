"""Colour renders for figures (offscreen; ``MUJOCO_GL=egl`` or ``osmesa``, never a display)."""
from __future__ import annotations

import mujoco
import numpy as np


def free_camera(lookat, distance: float, azimuth: float, elevation: float) -> mujoco.MjvCamera:
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = lookat
    cam.distance = distance
    cam.azimuth = azimuth
    cam.elevation = elevation
    return cam


def add_arrows(scene: mujoco.MjvScene, starts, ends, rgba=(0.9, 0.1, 0.1, 1.0), width: float = 0.0015) -> int:
    """Append arrows from ``starts`` to ``ends`` (world, m) to a visual scene; returns how many fit."""
    n = 0
    for a, b in zip(np.asarray(starts, float).reshape(-1, 3), np.asarray(ends, float).reshape(-1, 3)):
        if scene.ngeom >= scene.maxgeom:
            break
        g = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3), np.eye(3).ravel(),
                            np.asarray(rgba, np.float32))
        mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_ARROW, width, a, b)
        scene.ngeom += 1
        n += 1
    return n


class ColorRenderer:
    """A reusable offscreen colour renderer (close it, or use it as a context manager)."""

    def __init__(self, model: mujoco.MjModel, height: int = 360, width: int = 480,
                 show_collision: bool = False):
        self._r = mujoco.Renderer(model, height=height, width=width)
        self.option = mujoco.MjvOption()
        if show_collision:
            self.option.geomgroup[3] = 1

    def render(self, data: mujoco.MjData, camera, arrows=None) -> np.ndarray:
        """Render ``data``; ``arrows``: optional (starts (N, 3), ends (N, 3), rgba) drawn on top
        (e.g. contact normals)."""
        self._r.update_scene(data, camera=camera, scene_option=self.option)
        if arrows is not None:
            add_arrows(self._r.scene, *arrows)
        return self._r.render().copy()

    def close(self):
        if self._r is not None:
            self._r.close()
            self._r = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
