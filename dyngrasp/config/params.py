"""``params.yaml``: loading and validation, with errors that name the offending key."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import yaml

from dyngrasp.infra.executors import ExecutorConfig
from dyngrasp.sim.objects import DEFAULT_SIZE_RANGES, TRAINING_TYPES
from dyngrasp.infra.paths import REPO_ROOT
from dyngrasp.sim.perception import VIEW_CELLS_M
from dyngrasp.infra.checks import ParamsError
from dyngrasp.infra.checks import check_count
from dyngrasp.infra.checks import check_number
from dyngrasp.infra.checks import check_range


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


def _section(params, name, src):
    sec = params.get(name)
    if not isinstance(sec, dict):
        raise ParamsError(f"{src}: missing section {name!r}")
    return sec


def validate(params: dict, src: str = "params") -> None:
    """Raise :class:`ParamsError` for the first bad value found (sections in the order of params.yaml's
    dependencies: scene, objects, episode, randomization, action space, data, then the optional ones)."""
    check_count(params.get("seed"), "seed", minimum=0, src=src)
    for check in (_validate_scene, _validate_objects, _validate_episode, _validate_randomization,
                  _validate_action_space, _validate_data):
        check(params, src)
    for name, check in (("train", _validate_train), ("hand_study", _validate_hand_study),
                        ("evaluate", _validate_evaluate), ("q1", _validate_q1)):
        if params.get(name) is not None:
            check(params[name], src)
    if params.get("executor") is not None:
        ExecutorConfig.from_params(params, 1, src)
    _validate_world(params, src)


def _validate_scene(params: dict, src: str) -> None:
    """params ``scene``: camera, frictions, workspace."""
    sc = _section(params, "scene", src)
    check_number(sc.get("camera_height_m"), "scene.camera_height_m", 0.1, 3.0, src=src)
    check_number(sc.get("camera_fovy_deg"), "scene.camera_fovy_deg", 5, 120, src=src)
    check_number(sc.get("table_friction"), "scene.table_friction", 0.0, 3.0, src=src)
    check_number(sc.get("object_friction"), "scene.object_friction", 0.0, 3.0, src=src)
    check_number(sc.get("workspace_half_m"), "scene.workspace_half_m", 0.0, 0.1, src=src)


def _validate_objects(params: dict, src: str) -> None:
    """params ``objects``: density and the size range of every training shape."""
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


def _validate_episode(params: dict, src: str) -> None:
    """params ``episode``: timestep, lift, pushes, penetration tolerance."""
    ep = _section(params, "episode", src)
    check_number(ep.get("timestep_s"), "episode.timestep_s", 1e-4, 0.01, src=src)
    check_number(ep.get("lift_height_m"), "episode.lift_height_m", 0.05, 1.0, src=src)
    check_count(ep.get("n_pushes"), "episode.n_pushes", 1, src=src)
    check_number(ep.get("push_force_max_n"), "episode.push_force_max_n", 0.0, 100.0, src=src)
    check_number(ep.get("penetration_tol_m"), "episode.penetration_tol_m", 1e-4, 0.05, src=src)


def _validate_randomization(params: dict, src: str) -> None:
    """params ``randomization``: the sim-to-real scales and depth noise."""
    rd = _section(params, "randomization", src)
    for k in ("friction_scale", "mass_scale", "actuator_scale"):
        check_range(rd.get(k), f"randomization.{k}", 0.01, 10.0, src=src)
    check_range(rd.get("depth_noise_m"), "randomization.depth_noise_m", 0.0, 0.01, src=src)


def _validate_action_space(params: dict, src: str) -> None:
    """params ``action_space``: the paper's sampling ranges."""
    asp = _section(params, "action_space", src)
    for k in ("x", "y", "z"):
        check_range(asp.get(k), f"action_space.{k}", -0.2, 0.2, src=src)
    for k in ("psi", "theta", "dphi"):
        check_range(asp.get(k), f"action_space.{k}", -math.pi, math.pi, src=src)
    check_range(asp.get("q"), "action_space.q", 0.0, 1.0, src=src)


def _validate_data(params: dict, src: str) -> None:
    """params ``data``: dataset sizes, seeds, workers, the heat map."""
    dt = _section(params, "data", src)
    for k in ("n_grasp_objects", "grasps_per_object", "n_gesture_images", "objects_per_shard",
              "heatmap_trials", "card_trials"):
        check_count(dt.get(k), f"data.{k}", 1, src=src)
    for k in ("grasp_seed", "gesture_seed", "figure_seed"):
        check_count(dt.get(k), f"data.{k}", 0, src=src)
    check_count(dt.get("n_workers"), "data.n_workers", 0, src=src)
    if not isinstance(dt.get("gesture_balance", False), bool):
        raise ParamsError(f"{src}: data.gesture_balance must be true or false, got {dt.get('gesture_balance')!r}")
    check_number(dt.get("heatmap_step_m"), "data.heatmap_step_m", 0.001, 0.03, src=src)


def _validate_train(tr: dict, src: str) -> None:
    """params ``train``: the split, the schedules of both networks, the on-policy rounds."""
    sp = tr.get("split")
    if not isinstance(sp, list) or len(sp) != 3 or any(not isinstance(v, (int, float)) or v < 0 for v in sp) \
            or abs(sum(sp) - 1) > 1e-9:
        raise ParamsError(f"{src}: train.split must be three non-negative fractions summing to 1, got {sp!r}")
    check_count(tr.get("split_seed"), "train.split_seed", 0, src=src)
    check_count(tr.get("seed"), "train.seed", 0, src=src)
    check_count(tr.get("threads"), "train.threads", 1, src=src)
    for net in ("gsnn", "dgqnn"):
        t = tr.get(net)
        if not isinstance(t, dict):
            raise ParamsError(f"{src}: missing train.{net}")
        check_number(t.get("lr"), f"train.{net}.lr", 1e-8, 10.0, src=src)
        check_count(t.get("batch_size"), f"train.{net}.batch_size", 1, src=src)
        check_count(t.get("epochs"), f"train.{net}.epochs", 1, src=src)
        check_number(t.get("momentum"), f"train.{net}.momentum", 0.0, 0.999, src=src)
        check_number(t.get("dropout"), f"train.{net}.dropout", 0.0, 0.95, src=src)
        v = t.get("view_cell_m", 0.0)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or (
                v and not any(abs(v - c) < 1e-9 for c in VIEW_CELLS_M)):
            raise ParamsError(f"{src}: train.{net}.view_cell_m must be 0 or one of {VIEW_CELLS_M}, got {v!r}")
        if t.get("class_weight", "none") not in ("none", "balanced"):
            raise ParamsError(f"{src}: train.{net}.class_weight must be none or balanced, "
                              f"got {t.get('class_weight')!r}")
        check_count(t.get("members", 1), f"train.{net}.members", 1, src=src)
        if not isinstance(t.get("flip_augment", False), bool):
            raise ParamsError(f"{src}: train.{net}.flip_augment must be true or false, got {t.get('flip_augment')!r}")
        check_number(t.get("kappa", 1.0), f"train.{net}.kappa", 0.0, 10.0, src=src)
    if tr.get("onpolicy") is not None:
        op = tr["onpolicy"]
        if not isinstance(op, dict):
            raise ParamsError(f"{src}: train.onpolicy must be a section")
        check_count(op.get("rounds"), "train.onpolicy.rounds", 0, src=src)
        for k in ("n_objects", "grasps_per_object"):
            check_count(op.get(k), f"train.onpolicy.{k}", 1, src=src)
        check_count(op.get("seed"), "train.onpolicy.seed", 0, src=src)
        n_top = check_count(op.get("n_top"), "train.onpolicy.n_top", 0, src=src)
        if n_top > op["grasps_per_object"]:
            raise ParamsError(f"{src}: train.onpolicy.n_top ({n_top}) exceeds grasps_per_object "
                              f"({op['grasps_per_object']})")


def _validate_hand_study(hs: dict, src: str) -> None:
    """params ``hand_study``: the hand stage's counts and seed."""
    for k in ("n_shapes", "per_object", "agreement_episodes", "card_placements", "card_actions",
              "prism_actions", "closing_shapes", "timestep_per_class", "reach_objects", "reach_actions"):
        check_count(hs.get(k), f"hand_study.{k}", 1, src=src)
    check_count(hs.get("n_ycb"), "hand_study.n_ycb", 0, src=src)
    check_count(hs.get("seed"), "hand_study.seed", 0, src=src)
    check_count(hs.get("n_workers"), "hand_study.n_workers", 0, src=src)


def _validate_world(params: dict, src: str) -> None:
    """params ``world``: perception check and settling time."""
    wd = _section(params, "world", src)
    check_count(wd.get("n_perception_objects"), "world.n_perception_objects", 1, src=src)
    check_count(wd.get("perception_seed"), "world.perception_seed", 0, src=src)
    check_number(wd.get("settle_s"), "world.settle_s", 0.0, 5.0, src=src)


def _validate_evaluate(ev, src: str) -> None:
    if not isinstance(ev, dict):
        raise ParamsError(f"{src}: evaluate must be a section")
    for k in ("trials", "n_candidates", "static_samples", "static_anneal", "study_top", "study_random",
              "study_trials", "selection_trials", "spread_draws"):
        check_count(ev.get(k), f"evaluate.{k}", 1, src=src)
    for k in ("seed", "cem_iterations", "n_workers", "max_objects"):
        check_count(ev.get(k), f"evaluate.{k}", 0, src=src)
    # the evaluation's vocabulary (methods, sets, gesture choice) is checked where it lives, by the evaluate layer
    # (evaluation.check_params, when a stage reads the section), so that the stages that never evaluate do
    # not depend on it
    for k in ("gsnn_checkpoint", "dgqnn_checkpoint", "dgqnn_round0_checkpoint"):
        if not isinstance(ev.get(k), str) or not ev[k]:
            raise ParamsError(f"{src}: evaluate.{k} must be a file path")


def _validate_q1(q, src: str) -> None:
    if not isinstance(q, dict):
        raise ParamsError(f"{src}: q1 must be a section")
    mus = q.get("mu")
    if not isinstance(mus, list) or len(mus) < 2 or any(
            isinstance(m, bool) or not isinstance(m, (int, float)) or not 0 <= m <= 3 for m in mus):
        raise ParamsError(f"{src}: q1.mu must be a list of at least 2 friction coefficients in [0, 3], got {mus!r}")
    check_count(q.get("prism_trials"), "q1.prism_trials", 1, src=src)
    check_count(q.get("seed"), "q1.seed", 0, src=src)
