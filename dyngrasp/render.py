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


class ColorRenderer:
    """A reusable offscreen colour renderer (close it, or use it as a context manager)."""

    def __init__(self, model: mujoco.MjModel, height: int = 360, width: int = 480,
                 show_collision: bool = False):
        self._r = mujoco.Renderer(model, height=height, width=width)
        self.option = mujoco.MjvOption()
        if show_collision:
            self.option.geomgroup[3] = 1

    def render(self, data: mujoco.MjData, camera) -> np.ndarray:
        self._r.update_scene(data, camera=camera, scene_option=self.option)
        return self._r.render().copy()

    def close(self):
        if self._r is not None:
            self._r.close()
            self._r = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
