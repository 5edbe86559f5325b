"""``params.yaml``: loading and validation, with errors that name the offending key."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import yaml

from .objects import DEFAULT_SIZE_RANGES, TRAINING_TYPES
from .paths import REPO_ROOT
from .scene import CameraConfig, SceneConfig


class ParamsError(ValueError):
    """A bad value in params.yaml (or in parameters passed to a notebook)."""


def load_params(path: str | Path | None = None) -> dict[str, Any]:
    """Read and validate a params file (default: the repository's ``params.yaml``)."""
    path = Path(path or REPO_ROOT / "params.yaml")
    if not path.is_file():
        raise FileNotFoundError(f"params file not found: {path}")
    try:
        params = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ParamsError(f"{path}: not valid YAML ({exc})") from exc
    if not isinstance(params, dict):
        raise ParamsError(f"{path}: expected a mapping at the top level")
    validate(params, str(path))
    return params


def _num(value, key: str, lo=None, hi=None, integer=False, src="params") -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParamsError(f"{src}: {key} must be a number, got {value!r}")
    if integer and int(value) != value:
        raise ParamsError(f"{src}: {key} must be an integer, got {value!r}")
    if not math.isfinite(value):
        raise ParamsError(f"{src}: {key} must be finite, got {value!r}")
    if lo is not None and value < lo:
        raise ParamsError(f"{src}: {key} = {value} must be >= {lo}")
    if hi is not None and value > hi:
        raise ParamsError(f"{src}: {key} = {value} must be <= {hi}")
    return value


def check_count(value, key: str, minimum: int = 1, src: str = "params") -> int:
    """A non-negative integer count (e.g. number of samples) >= ``minimum``."""
    return int(_num(value, key, lo=minimum, integer=True, src=src))


def check_range(value, key: str, lo=None, hi=None, src: str = "params") -> tuple[float, float]:
    """A ``[low, high]`` pair with ``low <= high`` (inverted ranges are an error)."""
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ParamsError(f"{src}: {key} must be a [low, high] pair, got {value!r}")
    a = _num(value[0], f"{key}[0]", lo, hi, src=src)
    b = _num(value[1], f"{key}[1]", lo, hi, src=src)
    if a > b:
        raise ParamsError(f"{src}: {key} = [{a}, {b}] is inverted (low > high)")
    return float(a), float(b)


def _section(params, name, src):
    sec = params.get(name)
    if not isinstance(sec, dict):
        raise ParamsError(f"{src}: missing section {name!r}")
    return sec


def validate(params: dict, src: str = "params") -> None:
    """Raise :class:`ParamsError` for the first bad value found."""
    check_count(params.get("seed"), "seed", minimum=0, src=src)
    sc = _section(params, "scene", src)
    _num(sc.get("camera_height_m"), "scene.camera_height_m", 0.1, 3.0, src=src)
    _num(sc.get("camera_fovy_deg"), "scene.camera_fovy_deg", 5, 120, src=src)
    _num(sc.get("table_friction"), "scene.table_friction", 0.0, 3.0, src=src)
    _num(sc.get("object_friction"), "scene.object_friction", 0.0, 3.0, src=src)
    _num(sc.get("workspace_half_m"), "scene.workspace_half_m", 0.0, 0.1, src=src)
    ob = _section(params, "objects", src)
    check_range(ob.get("density_kg_m3"), "objects.density_kg_m3", 10, 20000, src=src)
    sizes = ob.get("sizes")
    if not isinstance(sizes, dict):
        raise ParamsError(f"{src}: missing objects.sizes")
    for kind in TRAINING_TYPES:
        if kind not in sizes:
            raise ParamsError(f"{src}: objects.sizes has no entry for shape type {kind!r}")
        for dim in DEFAULT_SIZE_RANGES[kind]:
            if dim not in sizes[kind]:
                raise ParamsError(f"{src}: objects.sizes.{kind} lacks {dim!r}")
            check_range(sizes[kind][dim], f"objects.sizes.{kind}.{dim}", 0.0005, 0.5, src=src)
    for kind in sizes:
        if kind not in TRAINING_TYPES:
            raise ParamsError(f"{src}: objects.sizes.{kind}: unknown shape type "
                              f"(expected {', '.join(TRAINING_TYPES)})")
    wd = _section(params, "world", src)
    check_count(wd.get("n_perception_objects"), "world.n_perception_objects", 1, src=src)
    check_count(wd.get("perception_seed"), "world.perception_seed", 0, src=src)
    _num(wd.get("settle_s"), "world.settle_s", 0.0, 5.0, src=src)


def scene_config(params: dict) -> SceneConfig:
    sc = params["scene"]
    return SceneConfig(table_friction=float(sc["table_friction"]),
                       object_friction=float(sc["object_friction"]),
                       camera=CameraConfig(height=float(sc["camera_height_m"]),
                                           fovy_deg=float(sc["camera_fovy_deg"])))


def size_ranges(params: dict) -> dict[str, dict[str, tuple[float, float]]]:
    return {k: {d: tuple(map(float, r)) for d, r in v.items()} for k, v in params["objects"]["sizes"].items()}
