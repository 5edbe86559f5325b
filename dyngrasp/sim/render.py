"""Colour renders for figures (offscreen; ``MUJOCO_GL=egl`` or ``osmesa``, never a display)."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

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


# --------------------------------------------------------------------------- saved panels
# Stages that render (Figures 2, 7, 9) save their images as plot data: one PNG per panel plus
# an index.json of what each shows. The `figures` stage composes and labels them, so restyling
# a figure never re-runs a simulation.

PANEL_INDEX = "index.json"


def save_panels(out_dir, panels: dict[str, tuple[np.ndarray, dict]]) -> Path:
    """Write ``{name: (rgb image, metadata)}`` as ``<name>.png`` and one ``index.json``.

    PNG bytes depend only on the pixels (no timestamp, no software tag); the folder is
    emptied first so a re-run leaves no stale panel.
    """
    from PIL import Image

    out = Path(out_dir)
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    index = {}
    for name, (img, meta) in panels.items():
        if not name or "/" in name or name.startswith("."):
            raise ValueError(f"bad panel name {name!r}")
        arr = np.asarray(img)
        if arr.dtype != np.uint8 or arr.ndim != 3 or arr.shape[2] not in (3, 4):
            raise ValueError(f"panel {name!r}: expected an RGB(A) uint8 image, got {arr.dtype} {arr.shape}")
        Image.fromarray(arr).save(out / f"{name}.png", format="PNG", optimize=False)
        index[name] = dict(meta)
    (out / PANEL_INDEX).write_text(json.dumps(index, indent=2, sort_keys=True, default=float) + "\n")
    return out


def load_panels(out_dir) -> dict[str, tuple[np.ndarray, dict]]:
    """The panels :func:`save_panels` wrote, in the index's order."""
    from PIL import Image

    out = Path(out_dir)
    idx = out / PANEL_INDEX
    if not idx.is_file():
        raise FileNotFoundError(f"no rendered panels in {out} (missing {PANEL_INDEX}; run the stage that renders them)")
    index = json.loads(idx.read_text())
    return {name: (np.asarray(Image.open(out / f"{name}.png").convert("RGB")), meta) for name, meta in index.items()}


def px_per_m(model: mujoco.MjModel, distance: float, height_px: int) -> float:
    """Pixels per metre at the look-at point of a free camera ``distance`` away (for scale bars)."""
    fovy = np.deg2rad(float(model.vis.global_.fovy))
    return float(height_px / (2.0 * distance * np.tan(fovy / 2.0)))
