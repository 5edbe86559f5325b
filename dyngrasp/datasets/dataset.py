"""The grasp and gesture datasets: sharded Parquet, resumable, worker-count independent.

Layout of a dataset folder::

    config.json            what is being generated and by which code (its key guards against mixing runs)
    shard-00000.parquet    objects [0, K), all their rows
    shard-00001.parquet    objects [K, 2K), ...
    manifest.json          written last: counts, seeds, params hash, per-shard sha256

Object ``i`` draws everything from ``numpy.random.default_rng([seed, i])`` and grasp ``j``
of it from ``default_rng([seed, i, j + 1])``: a row depends only on the seed and its
indices, never on the number of workers, on the executor (this machine's processes or a Dask
cluster, :mod:`dyngrasp.infra.executors`) or on which shards were already done. Workers compute
shards; this process writes each one as it arrives, to a temporary file renamed into place, so a run killed at any point (Ctrl-C,
``kill -9``) leaves only whole shards; a re-run skips them and produces the remaining ones,
and the final dataset is byte-identical to an uninterrupted run.
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import time
from dataclasses import asdict, dataclass, field, replace
from functools import partial
from pathlib import Path

import mujoco
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from dyngrasp.sim import objects, perception
from dyngrasp.infra.executors import ExecutorConfig, run_shards
from dyngrasp.infra.io import atomic_path, atomic_write_text, file_sha256, tree_sha256
from dyngrasp.infra.layers import source_hash
from dyngrasp.infra.paths import HAND_DIR
from dyngrasp.infra.rng import grasp_key, stream
from dyngrasp.sim.gestures import GESTURES
from dyngrasp.sim.actions import ACTION_NAMES
from dyngrasp.sim.episode.cpu import EpisodeConfig, Randomization, run_episode
from dyngrasp.sim.scene import SceneConfig, build_scene
from dyngrasp.sim.scene import random_placement, settle
from dyngrasp.sim.actions import ActionSpace
from dyngrasp.infra.checks import config_range
from dyngrasp.sim.gestures import gesture_label
from dyngrasp.sim.perception import DepthCamera, estimate_pose

DATASET_VERSION = 2  # 2: canonical height maps, class-balanced gesture sets
BACKENDS = ("cpu", "mjwarp")


# --------------------------------------------------------------------------- configuration


@dataclass
class GenConfig:
    """Everything that determines a generated dataset (hashed into its manifest).

    Args:
        kind: ``"grasp"`` (labelled grasp episodes) or ``"gesture"`` (one depth image and
            gesture label per object).
        n_objects: Number of objects; object ``i`` draws from ``default_rng([seed, i])``.
        grasps_per_object: Grasp episodes per object (grasp set; 1 for a gesture set).
        seed: Seed of the whole dataset (non-negative).
        objects_per_shard: Objects per Parquet shard (the unit of work and of resumption).
        object_types: Training shape types drawn from (some of ``objects.TRAINING_TYPES``).
        size_ranges: Size ranges (m) per type (default ``objects.DEFAULT_SIZE_RANGES``).
        density: Range of the object density (kg/m^3), drawn uniformly per object.
        workspace_half: Half side (m) of the square the object's footprint centre is placed in.
        settle_s: Time (s) the object is left to settle before the depth image.
        action_space: The sampling space of grasp actions (an ``ActionSpace`` or its dict).
        randomization: Ranges of ``friction_scale``, ``mass_scale`` and ``actuator_scale``
            drawn per episode, or ``None`` for none.
        depth_noise: Range (m) of the standard deviation of Gaussian depth noise, drawn per
            object (at most 1 cm).
        episode: The grasp episode's settings (:class:`~dyngrasp.sim.episode.cpu.EpisodeConfig`).
        scene: The scene (table, friction, camera) (:class:`~dyngrasp.sim.scene.SceneConfig`).
        balance_gestures: Gesture set: redraw object ``i`` until its label is
            ``GESTURES[i % 3]``, so the classes are equally frequent.
        policy: Grasp set: who chooses the actions; ``None`` for uniform actions, else the
            on-policy round's dict (:func:`dyngrasp.datasets.onpolicy.round_config`).
        backend: Who simulates the episodes: ``"cpu"`` (MuJoCo, bit-reproducible) or
            ``"mjwarp"`` (MuJoCo Warp batches, :func:`dyngrasp.datasets.mjwarp.generate`).

    Raises:
        ValueError: A field is out of range or unknown (the message names it).
    """

    kind: str  # "grasp" or "gesture"
    n_objects: int
    grasps_per_object: int = 1
    seed: int = 0
    objects_per_shard: int = 20
    object_types: tuple = objects.TRAINING_TYPES
    size_ranges: dict = field(default_factory=lambda: objects.DEFAULT_SIZE_RANGES)
    density: tuple = (300.0, 900.0)
    workspace_half: float = 0.05
    settle_s: float = 0.3
    action_space: ActionSpace = field(default_factory=ActionSpace)
    randomization: dict | None = None  # ranges of friction_scale, mass_scale, actuator_scale
    depth_noise: tuple = (0.0, 0.0)  # std of Gaussian depth noise [m], drawn per object
    episode: EpisodeConfig = field(default_factory=EpisodeConfig)
    scene: SceneConfig = field(default_factory=SceneConfig)
    balance_gestures: bool = False  # gesture set: object i is drawn until its label is GESTURES[i % 3]
    policy: dict | None = None  # grasp set: who chooses the actions (None: uniform; see dyngrasp.datasets.onpolicy)
    # who simulates the episodes: "cpu" (MuJoCo, bit-reproducible) or "mjwarp" (batched MuJoCo Warp,
    # float32, dyngrasp.datasets.mjwarp.generate): in the hash, so the two never share a folder
    backend: str = "cpu"

    def __post_init__(self):
        if self.kind not in ("grasp", "gesture"):
            raise ValueError(f"dataset kind must be 'grasp' or 'gesture', got {self.kind!r}")
        if self.backend not in BACKENDS:
            raise ValueError(f"dataset backend must be one of {', '.join(BACKENDS)}, got {self.backend!r}")
        for name in ("n_objects", "grasps_per_object", "objects_per_shard"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise ValueError(f"{name} must be a positive integer, got {v!r}")
        if not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {self.seed!r}")
        for t in self.object_types:
            if t not in objects.TRAINING_TYPES:
                raise ValueError(f"unknown object type {t!r}; expected one of {', '.join(objects.TRAINING_TYPES)}")
        self.density = config_range("density", self.density, 1.0)
        self.depth_noise = config_range("depth_noise", self.depth_noise, 0.0, 0.01)
        if self.randomization:
            for k in ("friction_scale", "mass_scale", "actuator_scale"):
                if k not in self.randomization:
                    raise ValueError(f"randomization lacks {k!r}")
                self.randomization[k] = config_range(f"randomization {k}", self.randomization[k], 0.01, 10.0)
        if isinstance(self.action_space, dict):
            self.action_space = ActionSpace(**self.action_space)

    @classmethod
    def from_params(cls, params: dict, kind: str, n_objects: int | None = None, seed: int | None = None) -> "GenConfig":
        """The dataset of ``kind`` ("grasp" or "gesture") from params (``data``, ``objects``, ``scene``,
        ``world``, ``action_space``, ``randomization``, ``episode``); ``n_objects``/``seed`` override
        the data section's (a one-object grasp config is the world of the evaluation and studies)."""
        d, r = params["data"], params["randomization"]
        grasp = kind == "grasp"
        return cls(
            kind=kind,
            n_objects=int(n_objects if n_objects is not None else (d["n_grasp_objects"] if grasp else d["n_gesture_images"])),
            grasps_per_object=int(d["grasps_per_object"]) if grasp else 1,
            seed=int(seed if seed is not None else (d["grasp_seed"] if grasp else d["gesture_seed"])),
            objects_per_shard=int(d["objects_per_shard"]) if grasp else 10 * int(d["objects_per_shard"]),
            size_ranges=objects.size_ranges_from_params(params),
            density=tuple(params["objects"]["density_kg_m3"]),
            workspace_half=float(params["scene"]["workspace_half_m"]),
            settle_s=float(params["world"]["settle_s"]),
            action_space=ActionSpace(**{k: tuple(v) for k, v in params["action_space"].items()}),
            randomization={k: tuple(r[k]) for k in ("friction_scale", "mass_scale", "actuator_scale")},
            depth_noise=tuple(r["depth_noise_m"]),
            episode=EpisodeConfig.from_params(params),
            scene=SceneConfig.from_params(params),
            balance_gestures=bool(d.get("gesture_balance", False)) and not grasp,
        )

    @property
    def n_shards(self) -> int:
        return -(-self.n_objects // self.objects_per_shard)

    def to_json(self) -> dict:
        d = asdict(self)
        if d["policy"] is None:
            del d["policy"]  # uniform data: the hash of datasets made before policies existed
        if d["backend"] == "cpu":
            del d["backend"]  # and before backends existed
        d["object_types"] = list(self.object_types)
        d["version"] = DATASET_VERSION
        return json.loads(json.dumps(d, default=float))

    def hash(self) -> str:
        return hashlib.sha256(json.dumps(self.to_json(), sort_keys=True).encode()).hexdigest()[:16]


def code_key(modules: tuple[str, ...] = ()) -> str:
    """What a dataset's rows depend on besides its configuration: the source of this module, of
    ``modules`` (an ``object_rows``'s) and of everything they import (the episode, the scene, the
    objects), and the hand's model files. A module outside the library (a test's, a script's)
    enters by its file's bytes."""
    import sys

    inside = [m for m in modules if m == "dyngrasp" or m.startswith("dyngrasp.")]
    h = hashlib.sha256((source_hash([__name__, *inside]) + tree_sha256(HAND_DIR)).encode())
    for m in sorted(set(modules) - set(inside)):
        f = getattr(sys.modules.get(m), "__file__", None)
        h.update(m.encode() + b"\0" + (file_sha256(f).encode() if f else b"?"))
    return h.hexdigest()[:16]


# --------------------------------------------------------------------------- one object

def perceive_scene(scene, data, rng, noise_range):
    """What the overhead camera sees of a settled scene: (native depth with noise drawn from
    ``rng`` in ``noise_range`` [m], pooled 32 x 24 depth, canonical height map, pose estimate or
    None, the noise's std)."""
    cam = scene.config.camera
    with perception.DepthCamera(scene) as dc:
        depth = dc.render(data)
    sigma = float(rng.uniform(*noise_range)) if noise_range[1] > 0 else 0.0
    if sigma > 0:
        depth = (depth + rng.normal(0.0, sigma, size=depth.shape)).astype(np.float32)
    pooled = perception.pool_depth(depth)
    px = perception.object_pixels(depth, cam)  # back-projected once, for both
    try:
        est = perception.estimate_pose(depth, cam, pixels=px)
    except perception.PerceptionError:
        est = None
    canonical = (np.zeros(perception.CANONICAL_SHAPE, np.float32) if est is None else
                 perception.canonical_heightmap(depth, cam, est.centroid, est.phi0, pixels=px))
    return depth, pooled, canonical, est, sigma


MAX_BALANCE_DRAWS = 10_000


def draw_object(cfg: GenConfig, i: int, rng: np.random.Generator) -> objects.ObjectModel:
    """Object ``i`` of a dataset: a uniformly drawn training type and size; with
    ``cfg.balance_gestures``, redrawn (type, sizes and density, all from ``rng``) until the
    labelling rule gives it the gesture ``GESTURES[i % 3]``, so the three classes are equally
    frequent whatever the size ranges make of them."""
    types = cfg.object_types
    if not cfg.balance_gestures:
        kind = types[int(rng.integers(len(types)))]
        return objects.random_training_object(rng, kind=kind, density=cfg.density, ranges=cfg.size_ranges,
                                              name=f"{kind}_{i}")
    want = GESTURES[i % len(GESTURES)]
    for _ in range(MAX_BALANCE_DRAWS):
        kind = types[int(rng.integers(len(types)))]
        params = objects.sample_params(kind, rng, cfg.size_ranges)
        dens = float(rng.uniform(*cfg.density))
        if gesture_label(objects.shape_extents(kind, params)) != want:
            continue
        obj = objects.make_shape(kind, params, rng, density=dens, name=f"{kind}_{i}")
        obj.params["density"] = dens
        if gesture_label(obj.extents) == want:  # the mesh's extents decide (spheres are facetted)
            return obj
    raise ValueError(f"no {want} object among {MAX_BALANCE_DRAWS} draws from the size ranges "
                     f"of {', '.join(types)}: widen them or turn off balance_gestures")


def settled_scene(obj, xy, yaw: float, cfg: GenConfig):
    """The scene of ``obj`` placed at ``xy``, ``yaw``, at the episode timestep, settled."""
    sc = build_scene(obj, pos_xy=xy, yaw=yaw, config=replace(cfg.scene, timestep=cfg.episode.timestep))
    data = sc.new_data()
    settle(sc, data, cfg.settle_s)
    return sc, data


def physics_state(scene, data) -> np.ndarray:
    """The full physics state (``mjSTATE_PHYSICS``) an episode starts from."""
    state = np.zeros(mujoco.mj_stateSize(scene.model, mujoco.mjtState.mjSTATE_PHYSICS))
    mujoco.mj_getState(scene.model, data, state, mujoco.mjtState.mjSTATE_PHYSICS)
    return state


@dataclass(frozen=True)
class PlacedSample:
    """Object ``i`` of a generated set: drawn, placed, settled and seen by the camera."""

    obj: object
    scene: object
    data: object
    depth: np.ndarray  # native depth image with its noise [m]
    pooled: np.ndarray
    canonical: np.ndarray
    est: object  # pose estimate, None when nothing was perceived
    sigma: float  # depth-noise std [m]
    label: str  # the gesture rule's label from the true extents


def place_sample(cfg: GenConfig, i: int) -> PlacedSample:
    """Object ``i`` of ``cfg``'s set, all of it drawn from ``default_rng([seed, i])``: the same
    object, placement and noise whatever the number of workers (and in every kind of set)."""
    rng = stream(cfg.seed, i)
    obj = draw_object(cfg, i, rng)
    xy, yaw = random_placement(rng, cfg.workspace_half)
    sc, data = settled_scene(obj, xy, yaw, cfg)
    depth, pooled, canonical, est, sigma = perceive_scene(sc, data, rng, cfg.depth_noise)
    return PlacedSample(obj, sc, data, depth, pooled, canonical, est, sigma, gesture_label(obj.extents))


@dataclass
class GraspDraw:
    """The draws of one grasp of a grasp set, from its own generator (which then draws the push forces)."""

    rng: np.random.Generator
    phi0: float
    action: np.ndarray
    randomization: Randomization


def grasp_draws(cfg: GenConfig, i: int, est) -> list[GraspDraw]:
    """The uniform actions and randomisations of object ``i``'s grasps (``est``: its perceived pose or None)."""
    out = []
    for j in range(cfg.grasps_per_object):
        g_rng = stream(cfg.seed, i, grasp_key(j))
        phi0 = 0.0 if est is None else est.phi0
        action = cfg.action_space.sample(g_rng, phi0)
        out.append(GraspDraw(g_rng, phi0, action, Randomization.draw(g_rng, cfg.randomization)))
    return out


def perception_failed_row() -> dict:
    """The episode columns of a grasp that was never run: the object was not found in the depth image."""
    return {"Q": -1.0, "success": False, "x_cm2": np.inf, "lifted": False, "lift_rise_m": 0.0,
            "failure": "perception_failed", "sim_time_s": 0.0, "wall_time_s": 0.0, "n_steps": 0,
            "max_penetration_m": 0.0, "detail": "", "push_forces": []}


def object_rows_uniform(cfg: GenConfig, i: int) -> list[dict]:
    """All rows of object ``i``: one per grasp (grasp set) or one image (gesture set)."""
    ps = place_sample(cfg, i)
    obj, sc, data, est, label = ps.obj, ps.scene, ps.data, ps.est, ps.label
    base = object_record(obj, i, label, data, ps.pooled, ps.canonical, est, ps.sigma, cfg.seed)
    if cfg.kind == "gesture":
        return [{"sample": i, **base}]
    state = physics_state(sc, data)
    rows = []
    for j, g in enumerate(grasp_draws(cfg, i, est)):
        if est is None:
            res = perception_failed_row()
        else:
            res = run_episode(sc, state, est.centroid, label, g.action, g.rng, cfg.episode, g.randomization).as_row()
        rows.append(grasp_row(i * cfg.grasps_per_object + j, j, base, g.action, g.phi0, g.randomization, res))
    return rows


def object_record(obj, object_id: int, label: str, data, pooled, canonical, est, sigma: float, seed: int) -> dict:
    """The columns every row of an object carries: its identity, sizes and label, the two
    images, what perception estimated (NaN where it failed) and the true centre of mass."""
    com = data.body("object").xipos.copy()
    return {
        "object_id": object_id, "object_type": obj.kind, "object_params": json.dumps(obj.params, sort_keys=True),
        "object_mass": obj.mass, "extent_x": obj.extents[0], "extent_y": obj.extents[1],
        "extent_z": obj.extents[2], "gesture": label,
        "depth": pooled.astype(np.float32).tobytes(),
        "canonical": canonical.astype(np.float32).tobytes(),
        "centroid_x": np.nan if est is None else est.centroid[0],
        "centroid_y": np.nan if est is None else est.centroid[1],
        "centroid_z": np.nan if est is None else est.centroid[2],
        "phi0": np.nan if est is None else est.phi0,
        "com_x": com[0], "com_y": com[1], "com_z": com[2], "depth_noise_m": sigma, "seed": seed,
    }


def grasp_row(sample: int, grasp: int, base: dict, action, phi0: float, rnd: Randomization, result: dict,
              extra: dict | None = None) -> dict:
    """One grasp row: the object's record, the action (absolute phi and dphi = phi - phi0), the
    randomisation, ``extra`` columns and the episode's result, in that column order."""
    action = np.asarray(action, float)
    return {"sample": sample, "grasp": grasp, **base, **dict(zip(ACTION_NAMES, action.tolist())),
            "dphi": float(action[5] - phi0), **asdict(rnd), **(extra or {}), **result}


_SCHEMA_FLOATS = ("object_mass", "extent_x", "extent_y", "extent_z", "centroid_x", "centroid_y",
                  "centroid_z", "phi0", "com_x", "com_y", "com_z", "depth_noise_m")


def _to_table(rows: list[dict]) -> pa.Table:
    df = pd.DataFrame(rows)
    if "push_forces" in df:
        df["push_forces"] = df["push_forces"].apply(lambda v: np.asarray(v, np.float64))
    return pa.Table.from_pandas(df, preserve_index=False)


def _shard_path(out: Path, s: int) -> Path:
    return out / f"shard-{s:05d}.parquet"


def compute_shard(cfg: GenConfig, s: int, object_rows=None) -> tuple[int, pa.Table, dict]:
    """The rows of shard ``s`` as an Arrow table, with its wall-clock timing: (s, table, timing).

    ``object_rows(cfg, i)`` makes the rows of object ``i`` (default: uniform actions, or the
    gesture set's one image); it must be a module-level function (workers pickle it). Nothing
    is written: the process that owns the dataset folder writes it (:func:`write_shard`), so
    workers need no shared file system."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    object_rows = object_rows or object_rows_uniform
    lo, hi = s * cfg.objects_per_shard, min((s + 1) * cfg.objects_per_shard, cfg.n_objects)
    rows = []
    t0 = time.perf_counter()
    for i in range(lo, hi):
        rows.extend(object_rows(cfg, i))
    wall = time.perf_counter() - t0
    # wall-clock times differ from run to run: they go to a side file, not into the data
    episode_wall = float(sum(r.pop("wall_time_s", 0.0) for r in rows))
    timing = {"shard": s, "objects": hi - lo, "rows": len(rows), "wall_s": wall,
              "episode_wall_s": episode_wall,
              "sim_s": float(sum(r.get("sim_time_s", 0.0) for r in rows))}
    return s, _to_table(rows), timing


def write_shard(out: Path, s: int, table: pa.Table, timing: dict) -> int:
    """Write shard ``s`` into ``out`` atomically (a temporary file renamed into place, so a kill
    leaves the whole shard or none of it); its timing goes beside the data. Returns its rows."""
    final = _shard_path(Path(out), s)
    with atomic_path(final) as tmp:  # .shard-NNNNN.parquet.<pid>.tmp until it is whole
        pq.write_table(table, tmp, compression="zstd", write_statistics=False)
        tdir = timing_dir(out)
        tdir.mkdir(parents=True, exist_ok=True)
        (tdir / f"timing-{s:05d}.json").write_text(json.dumps(timing))
    return table.num_rows


def generate_shard(cfg: GenConfig, out: Path, s: int, object_rows=None) -> tuple[int, int]:
    """Compute and write shard ``s`` into ``out``: (shard index, number of rows)."""
    s, table, timing = compute_shard(cfg, s, object_rows)
    return s, write_shard(out, s, table, timing)


def timing_dir(out: str | Path) -> Path:
    """Where wall-clock timings of a dataset go: beside it, not in it (they differ per run)."""
    out = Path(out)
    return out.parent / f"{out.name}-timing"


def timings(out: str | Path) -> pd.DataFrame:
    """Per-shard wall-clock timings of the run(s) that produced ``out``."""
    return pd.DataFrame([json.loads(p.read_text()) for p in sorted(timing_dir(out).glob("timing-*.json"))])


def generate(cfg: GenConfig, out: str | Path, n_workers: int = 0, progress: bool = True,
             object_rows=None, executor: ExecutorConfig | None = None, client=None) -> dict:
    """Generate (or resume) the dataset ``cfg`` into folder ``out``; returns the manifest.

    ``executor`` says where the shards are computed (:mod:`dyngrasp.infra.executors`: this machine's
    processes or a Dask cluster); without it, ``n_workers`` local processes (0 or 1: this
    process). ``client``: an open ``distributed.Client`` to reuse. Shards stream back to this
    process as they finish and are written at once, so a run killed at any point (this process
    or a worker) keeps every finished shard; the bytes do not depend on the executor.
    ``object_rows``: see :func:`compute_shard` (what it does must be fixed by ``cfg``, whose
    hash guards the folder).

    Args:
        cfg: What to generate; its hash and the code's (:func:`code_key`) guard the folder (a
            different configuration's or code's leftovers in ``out`` are deleted, never mixed in).
        out: The dataset folder (created if missing); finished shards in it are kept and skipped.
        n_workers: Local worker processes when ``executor`` is not given (0 or 1: this process).
        progress: Show a progress bar counting shards.
        object_rows: ``object_rows(cfg, i)`` makes the rows of object ``i`` (a module-level
            function); ``None`` for uniform actions, or the gesture set's one image.
        executor: Where the shards are computed (:class:`~dyngrasp.infra.executors.ExecutorConfig`:
            the local process pool or a Dask cluster); ``None`` for ``n_workers`` local processes.
        client: An open ``distributed.Client`` to reuse (Dask executor only).

    Returns:
        The manifest (also written to ``out/manifest.json``): ``kind``, ``version``,
        ``params_hash``, ``code_key`` (:func:`code_key`), ``seed``, ``n_objects``, ``n_rows``, ``grasps_per_object``,
        ``objects_per_shard`` and ``shards`` (``file``, ``rows``, ``sha256`` of each). An
        already complete, verified dataset is returned as it is.

    Raises:
        ValueError: ``n_workers`` is not a non-negative integer, or ``cfg.backend`` is not
            ``"cpu"`` without an ``object_rows`` (MJWarp data come from its own generator).
        dyngrasp.infra.executors.ShardError: A shard kept failing after its retries.
    """
    out = Path(out)
    if isinstance(n_workers, bool) or not isinstance(n_workers, (int, np.integer)) or n_workers < 0:
        raise ValueError(f"n_workers must be a non-negative integer, got {n_workers!r}")
    executor = executor or ExecutorConfig("local", int(n_workers))
    if cfg.backend != "cpu" and object_rows is None:
        raise ValueError(f"a {cfg.backend} dataset is generated by dyngrasp.datasets.mjwarp.generate (the gpu extra)")
    cfg_json = cfg.to_json()
    digest = cfg.hash()
    code = code_key(() if object_rows is None else (getattr(object_rows, "func", object_rows).__module__,))
    out.mkdir(parents=True, exist_ok=True)
    cfg_file = out / "config.json"
    if cfg_file.exists():
        old = json.loads(cfg_file.read_text())
        if old.get("hash") != digest or old.get("code_key") != code:
            # a different configuration's or code's leftovers: start over (never mix two runs)
            for p in out.iterdir():
                if p.is_dir():
                    shutil.rmtree(p)
                else:
                    p.unlink()
    manifest_file = out / "manifest.json"
    if manifest_file.exists():
        man = json.loads(manifest_file.read_text())
        if man.get("params_hash") == digest and man.get("code_key") == code and verify(out, man):
            return man
        manifest_file.unlink()
    for p in out.glob(".shard-*.tmp"):
        p.unlink()  # leftovers of a killed run
    cfg_file.write_text(json.dumps({"hash": digest, "code_key": code, "config": cfg_json}, indent=2, sort_keys=True))
    todo = [s for s in range(cfg.n_shards) if not _shard_path(out, s).exists()]
    run_shards(partial(compute_shard, cfg, object_rows=object_rows), todo, executor, desc=f"{cfg.kind} dataset",
               progress=progress, client=client, on_result=lambda _, r: write_shard(out, *r),
               done=cfg.n_shards - len(todo))
    return _write_manifest(cfg, out, digest, code)


def _write_manifest(cfg: GenConfig, out: Path, digest: str, code: str) -> dict:
    shards = []
    n_rows = 0
    for s in range(cfg.n_shards):
        p = _shard_path(out, s)
        rows = pq.ParquetFile(p).metadata.num_rows
        n_rows += rows
        shards.append({"file": p.name, "rows": rows, "sha256": file_sha256(p)})
    man = {"kind": cfg.kind, "version": DATASET_VERSION, "params_hash": digest, "code_key": code, "seed": cfg.seed,
           "n_objects": cfg.n_objects, "n_rows": n_rows, "grasps_per_object": cfg.grasps_per_object,
           "objects_per_shard": cfg.objects_per_shard, "shards": shards}
    atomic_write_text(out / "manifest.json", json.dumps(man, indent=2, sort_keys=True))
    return man


def verify(out: str | Path, manifest: dict | None = None) -> bool:
    """True if every shard named in the manifest exists with its recorded checksum."""
    out = Path(out)
    man = manifest or json.loads((out / "manifest.json").read_text())
    for sh in man["shards"]:
        p = out / sh["file"]
        if not p.exists() or file_sha256(p) != sh["sha256"]:
            return False
    return True


def load(out: str | Path, columns: list[str] | None = None, optional: tuple = ()) -> pd.DataFrame:
    """Read a finished dataset (all shards, in sample order) as a DataFrame.

    ``optional``: columns read when the dataset has them and left out otherwise (a uniform
    grasp set has no ``round``); a missing column of ``columns`` is an error."""
    out = Path(out)
    mf = out / "manifest.json"
    if not mf.exists():
        raise FileNotFoundError(f"{out} has no manifest.json: the dataset is missing or unfinished")
    man = json.loads(mf.read_text())
    if optional and man["shards"]:
        have = set(pq.ParquetFile(out / man["shards"][0]["file"]).schema_arrow.names)
        columns = (list(columns) if columns is not None else None)
        if columns is not None:
            columns += [c for c in optional if c in have and c not in columns]
    frames = [pq.read_table(out / sh["file"], columns=columns).to_pandas() for sh in man["shards"]]
    return pd.concat(frames, ignore_index=True)


__all__ = ["GenConfig", "generate", "load", "verify", "draw_object", "perceive_scene", "place_sample",
           "PlacedSample", "settled_scene", "physics_state", "object_record", "grasp_row", "summary",
           "timings"]


# --------------------------------------------------------------------------- statistics

def summary(df: pd.DataFrame) -> dict:
    """Statistics of a grasp dataset frame: success per type and gesture, failure reasons."""
    fail = df.loc[~df["success"], "failure"].value_counts()
    by_type = df.groupby("object_type")["success"].agg(["mean", "size"])
    by_gesture = df.groupby("gesture")["success"].agg(["mean", "size"])
    return {
        "n_grasps": int(len(df)),
        "n_objects": int(df["object_id"].nunique()),
        "success_fraction": float(df["success"].mean()),
        "lifted_fraction": float(df["lifted"].mean()),
        "failure_reasons": {k: int(v) for k, v in fail.items()},
        "failure_fractions": {k: float(v / len(df)) for k, v in fail.items()},
        "success_by_type": {k: float(v) for k, v in by_type["mean"].items()},
        "grasps_by_type": {k: int(v) for k, v in by_type["size"].items()},
        "success_by_gesture": {k: float(v) for k, v in by_gesture["mean"].items()},
        "grasps_by_gesture": {k: int(v) for k, v in by_gesture["size"].items()},
        "mean_sim_time_s": float(df["sim_time_s"].mean()),
    }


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
