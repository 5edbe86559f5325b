"""Every notebook executes with papermill on tiny parameters (a broken notebook fails CI).

A notebook takes one params file (``params_file``) and output paths: the tiny parameters are the
repository's ``params.yaml`` with tiny overrides merged in (:func:`dyngrasp.config.profiles.merge`),
written into the test's tmp folder.
"""
import ast
import json
from pathlib import Path

import nbformat
import papermill
import pytest
import yaml

from dyngrasp import config
from dyngrasp.config import profiles
from dyngrasp.evaluate.evaluation import EvalConfig
from dyngrasp.learn import checkpoints
from dyngrasp.learn import schedule

REPO = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((REPO / "notebooks").glob("*.ipynb"))


def tiny_params(tmp, overrides: dict, whole: dict | None = None) -> dict:
    """``params.yaml`` with ``overrides`` merged in key by key and the ``whole`` entries
    (``{"section.key": value}``) replaced as they are, validated and written to ``tmp``:
    the notebook's ``params_file`` parameter."""
    params = profiles.merge(yaml.safe_load((REPO / "params.yaml").read_text()), overrides)
    for dotted, value in (whole or {}).items():
        *sections, key = dotted.split(".")
        node = params
        for sec in sections:
            node = node[sec]
        assert key in node, dotted
        node[key] = value
    config.validate(params, "tiny notebook params")
    f = tmp / "tiny_params.yaml"
    f.write_text(yaml.safe_dump(params, sort_keys=False))
    return {"params_file": str(f)}


# tiny parameters per notebook; output paths are redirected into the test's tmp folder
TINY = {
    "00_world.ipynb": lambda tmp: tiny_params(tmp, {"world": {"n_perception_objects": 7, "settle_s": 0.2}}) | {
        "fig_dir": str(tmp / "figures"), "metrics_file": str(tmp / "metrics" / "world.json"),
        "errors_file": str(tmp / "metrics" / "perception_errors.csv"),
    },
    "00b_hand.ipynb": lambda tmp: tiny_params(tmp, {"hand_study": {
        "n_shapes": 2, "n_ycb": 1, "per_object": 1, "agreement_episodes": 2, "card_placements": 1, "card_actions": 2,
        "prism_actions": 2, "n_workers": 0, "gallery_tries": 1, "closing_shapes": 1, "timestep_per_class": 1,
        "reach_objects": 1, "reach_actions": 2, "pinch_objects": 1}}) | {
        "plots_dir": str(tmp / "plots"), "fig_dir": str(tmp / "figures"),
        "metrics_file": str(tmp / "metrics" / "hand.json"),
    },
    "01_generate_data.ipynb": lambda tmp: tiny_params(tmp, {"data": {
        "n_grasp_objects": 6, "grasps_per_object": 2, "n_gesture_images": 10, "n_workers": 0, "heatmap_step_m": 0.03,
        "heatmap_trials": 1, "card_trials": 3}}) | {
        "data_dir": str(tmp / "data"), "fig_dir": str(tmp / "figures"),
        "metrics_file": str(tmp / "metrics" / "data.json"),
    },
}


def _tiny_data(tmp):
    """A tiny grasp and gesture dataset for the training notebooks (made once per session)."""
    from dyngrasp.datasets import dataset

    root = tmp.parent / "tiny-data"
    if not (root / "grasps" / "manifest.json").exists():
        dataset.generate(dataset.GenConfig(kind="grasp", n_objects=12, grasps_per_object=4, objects_per_shard=6,
                                           seed=1, settle_s=0.2), root / "grasps", progress=False)
        dataset.generate(dataset.GenConfig(kind="gesture", n_objects=40, objects_per_shard=20, seed=2,
                                           settle_s=0.2, balance_gestures=True), root / "gestures", progress=False)
    return root


def _train_params(tmp, net):
    root = _tiny_data(tmp)
    common = {"fig_dir": str(tmp / "figures"),
              "model_file": str(tmp / "models" / f"{net}.pt"), "metrics_file": str(tmp / "metrics" / f"{net}.json"),
              "history_file": str(tmp / "metrics" / f"{net}_history.csv")}
    if net == "gsnn":
        return tiny_params(tmp, {"train": {"gsnn": {"epochs": 2}, "gsnn_paper": {"epochs": 1}}}) | common | {
            "data_dir": str(root / "gestures"), "paper_model_file": str(tmp / "models" / "paper_gsnn.pt")}
    tiny = {"train": {"dgqnn": {"epochs": 2, "members": 2}, "dgqnn_paper": {"epochs": 1},
                      "onpolicy": {"rounds": 1, "n_objects": 2, "n_top": 1}},
            "data": {"n_workers": 0}}
    return tiny_params(tmp, tiny) | common | {"data_dir": str(root / "grasps"),
                                              "onpolicy_dir": str(tmp / "data" / "onpolicy"),
                                              "round0_model_file": str(tmp / "models" / "dgqnn_round0.pt"),
                                              "paper_model_file": str(tmp / "models" / "paper_dgqnn.pt"),
                                              "ablation_dir": str(tmp / "models" / "ablation"),
                                              "calibration_file": str(tmp / "metrics" / "cal.csv")}


TINY["02_train_gsnn.ipynb"] = lambda tmp: _train_params(tmp, "gsnn")
TINY["03_train_dgqnn.ipynb"] = lambda tmp: _train_params(tmp, "dgqnn")


def _tiny_models(tmp):
    """Untrained GSNN and DGQNN checkpoints (planning time and plumbing do not need trained weights)."""
    import torch

    from dyngrasp.learn import nets, training

    root = tmp.parent / "tiny-models"
    if not (root / "dgqnn.pt").exists():
        torch.manual_seed(0)
        cfg = schedule.TrainConfig(lr=0.01, batch_size=8, epochs=1, momentum=0.0)
        checkpoints.save_checkpoint(root / "gsnn.pt", nets.GSNN(view_cell_m=0.006), cfg)
        checkpoints.save_checkpoint(root / "dgqnn.pt", nets.DGQNN(view_cell_m=0.004), cfg)
        checkpoints.save_checkpoint(root / "dgqnn_paper_input.pt", nets.DGQNN(), cfg)
        checkpoints.save_checkpoint(root / "gsnn_paper_input.pt", nets.GSNN(), cfg)
    return root


def _eval_params(tmp):
    m = _tiny_models(tmp)
    tiny = {"evaluate": {"trials": 1, "n_workers": 0, "max_objects": 1,
                         "methods": ["paper", "ours", "ours_argmax", "ours_round0", "random", "centroid", "static"],
                         "selection_trials": 1, "spread_draws": 1, "spread_methods": ["ours", "random"],
                         "static_samples": 20, "static_anneal": 10, "gsnn_checkpoint": str(m / "gsnn.pt"),
                         "dgqnn_checkpoint": str(m / "dgqnn.pt"),
                         "dgqnn_round0_checkpoint": str(m / "dgqnn_paper_input.pt"), "study_top": 2,
                         "paper_gsnn_checkpoint": str(m / "gsnn_paper_input.pt"),
                         "paper_dgqnn_checkpoint": str(m / "dgqnn_paper_input.pt"),
                         "study_random": 2}}
    return tiny_params(tmp, tiny) | {
            "ablation_dir": str(tmp / "no-ablation"),
            "plots_dir": str(tmp / "plots"), "timings_file": str(tmp / "timings" / "evaluation.json"),
            "metrics_file": str(tmp / "metrics" / "evaluation.json"),
            "trials_file": str(tmp / "metrics" / "evaluation_trials.csv"), "fig_dir": str(tmp / "figures")}


def _q1_params(tmp):
    """The Q1 notebook reads the evaluation's per-trial table: make a tiny one first."""
    from dataclasses import replace

    from dyngrasp.evaluate import evaluation

    m = _tiny_models(tmp)
    trials = tmp.parent / "tiny-eval" / "evaluation_trials.csv"
    if not trials.exists():
        cfg = EvalConfig.from_params(config.load_params())
        cfg = replace(cfg, trials=1, methods=("ours", "static"), static_samples=20, static_anneal=10,
                      gsnn_checkpoint=str(m / "gsnn.pt"), dgqnn_checkpoint=str(m / "dgqnn.pt"),
                      gen=replace(cfg.gen, settle_s=0.2))
        df, _ = evaluation.evaluate({"thin": evaluation.set_sources("thin")[:1]}, cfg, progress=False)
        trials.parent.mkdir(parents=True, exist_ok=True)
        df.to_csv(trials, index=False)
    tiny = {"q1": {"prism_trials": 1},
            "evaluate": {"static_samples": 20, "static_anneal": 10, "gsnn_checkpoint": str(m / "gsnn.pt"),
                         "dgqnn_checkpoint": str(m / "dgqnn.pt")}}
    return tiny_params(tmp, tiny) | {
            "trials_file": str(trials), "metrics_file": str(tmp / "metrics" / "q1.json"),
            "curve_file": str(tmp / "metrics" / "q1_vs_mu.csv"), "fig_dir": str(tmp / "figures")}


def _figures_params(tmp):
    """The figures notebook draws the checkout's committed plot data into the test's folder."""
    return tiny_params(tmp, {}) | {
        "fig_dir": str(tmp / "figures"), "plots_dir": str(REPO / "plots"), "metrics_dir": str(REPO / "metrics"),
        "timings_dir": str(REPO / "timings"), "reports_dir": str(REPO / "reports"),
        "results_file": str(tmp / "RESULTS.md"), "stages_file": str(tmp / "stages.json"),
        "results_root": str(REPO), "rerun_dir": str(REPO / "reruns" / "amd-epyc-2026-12-17")}


def _hardware_params(tmp):
    """The twin on one object, one placement, two perturbations of two levels (the committed checkpoints)."""
    tiny = {"hardware_twin": {"placements": 1, "n_workers": 0, "calibration_poses": 15},
            "evaluate": {"gsnn_checkpoint": str(REPO / "models" / "gsnn.pt"),
                         "dgqnn_checkpoint": str(REPO / "models" / "dgqnn.pt")}}
    whole = {"hardware_twin.objects": ["d_cups"],
             "hardware_twin.levels": {"calibration_mm": [0, 10], "hand_strength": [1.0, 0.4]}}
    return tiny_params(tmp, tiny, whole) | {
            "run_dir": str(tmp / "runs"), "metrics_file": str(tmp / "metrics" / "hardware_twin.json"),
            "trials_file": str(tmp / "metrics" / "hardware_twin_trials.csv"),
            "figure_file": str(tmp / "figures" / "hardware_twin_robustness.png"),
            "views_file": str(tmp / "figures" / "hardware_twin_views.png"),
            "evaluation_metrics": str(REPO / "metrics" / "evaluation.json")}


TINY["07_hardware.ipynb"] = _hardware_params
TINY["04_evaluate.ipynb"] = _eval_params
TINY["06_figures.ipynb"] = _figures_params
TINY["05_q1_comparison.ipynb"] = _q1_params


def test_every_notebook_has_tiny_parameters():
    assert NOTEBOOKS, "no notebooks found"
    assert {nb.name for nb in NOTEBOOKS} <= set(TINY)


@pytest.mark.parametrize("nb", NOTEBOOKS, ids=lambda p: p.name)
def test_source_notebook_is_clean(nb):
    """Sources are committed without outputs and have a tagged parameters cell."""
    node = nbformat.read(nb, as_version=4)
    assert all(not c.get("outputs") for c in node.cells if c.cell_type == "code")
    assert any("parameters" in c.metadata.get("tags", []) for c in node.cells)


# What a parameters cell may hold besides params_file: paths (name ending so, or a value with a "/"),
# never a value of params.yaml (a notebook reads those from params_file, so nothing can drift).
PATH_SUFFIXES = ("_file", "_dir", "_root")
# 07_hardware only: which rig runs and how to reach a real one (README "Running on the real robot"),
# not values of params.yaml; dvc.yaml passes none of them (the twin is the default)
RIG_OPTIONS = {"backend", "dry_run", "confirm", "flange_hand", "rig_checked", "kinova_ip", "hand_port",
               "camera_serial"}


def _keys(node) -> set[str]:
    """Every key of a params mapping, at any depth."""
    if not isinstance(node, dict):
        return set()
    return set(node).union(*(_keys(v) for v in node.values()))


def _code(cell) -> str:
    """A code cell's source without IPython magics and shell escapes."""
    return "\n".join(ln for ln in cell.source.splitlines() if not ln.lstrip().startswith(("%", "!")))


@pytest.mark.parametrize("nb", NOTEBOOKS, ids=lambda p: p.name)
def test_parameters_cell_holds_only_the_params_file_and_paths(nb):
    cells = [c for c in nbformat.read(nb, as_version=4).cells if "parameters" in c.metadata.get("tags", [])]
    assert len(cells) == 1, f"{nb.name}: one cell tagged parameters"
    keys = _keys(yaml.safe_load((REPO / "params.yaml").read_text()))
    names = {}
    for node in ast.parse(_code(cells[0])).body:
        assert isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name), (
            f"{nb.name}: the parameters cell only assigns names, not {ast.unparse(node)!r}")
        names[node.targets[0].id] = node.value
    assert "params_file" in names, f"{nb.name} takes no params_file"
    for name, value in names.items():
        if name == "params_file" or (nb.name == "07_hardware.ipynb" and name in RIG_OPTIONS):
            continue
        assert name not in keys, f"{nb.name}: parameter {name} copies a params.yaml value: read it from params_file"
        path = isinstance(value, ast.Constant) and isinstance(value.value, str) and (
            name.endswith(PATH_SUFFIXES) or "/" in value.value)
        assert path, f"{nb.name}: parameter {name} = {ast.unparse(value)} is neither params_file nor a path"


@pytest.mark.parametrize("nb", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_cells_define_no_functions(nb):
    """Logic lives in the library: no code cell defines a function or a class (lambdas are expressions)."""
    for i, cell in enumerate(nbformat.read(nb, as_version=4).cells):
        if cell.cell_type != "code":
            continue
        defs = [n.name for n in ast.walk(ast.parse(_code(cell)))
                if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))]
        assert not defs, f"{nb.name} cell {i} defines {defs}: move them into dyngrasp"


@pytest.mark.parametrize("nb", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_executes(nb, tmp_path):
    out = tmp_path / nb.name
    papermill.execute_notebook(str(nb), str(out), parameters=TINY[nb.name](tmp_path),
                               kernel_name="python3", cwd=str(tmp_path), progress_bar=False)
    executed = nbformat.read(out, as_version=4)
    errors = [o for c in executed.cells for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors
    # a report shows results, not the return values of file writes
    texts = ["".join(o.get("data", {}).get("text/plain", "")) + "".join(o.get("text", ""))
             for c in executed.cells for o in c.get("outputs", [])]
    assert not [t for t in texts if "PosixPath(" in t]
    if nb.name == "00_world.ipynb":
        m = json.loads((tmp_path / "metrics" / "world.json").read_text())
        assert m["n_actuators"] == 6
        assert m["perception"]["n_objects"] == 7
        for f in ("world_depth.png", "perception_errors.png"):
            assert (tmp_path / "figures" / f).stat().st_size > 10_000
        from dyngrasp.sim.render import load_panels
        assert {m["gesture"] for _, m in load_panels(tmp_path / "plots" / "fig2_hand").values()} == {
            "medium_wrap", "power", "precision"}
    if nb.name == "00b_hand.ipynb":
        m = json.loads((tmp_path / "metrics" / "hand.json").read_text())
        for k in ("plausible_success_fraction", "label_agreement_slow", "card_best_action_placement_fraction",
                  "thumb_tip_below_fingertips_m", "aperture_m", "timestep_agreement_by_class", "closing_sequence",
                  "reach_exceeds_span", "unstable_simulation_fraction", "acceptance"):
            assert k in m
        assert set(m["timestep_agreement_by_class"]) == {"small", "medium", "large", "thin"}
        assert set(m["closing_sequence"]) == {"fingers_first", "thumb_first"}
        assert "cracker_box" in m["reach_exceeds_span"]  # 16 cm wide lying flat: wider than the open hand
        assert set(m["aperture_m"]) == {"medium_wrap", "power", "precision"}
        for f in ("hand_preshape.png", "arm_guarded_descent.png"):
            assert (tmp_path / "figures" / f).stat().st_size > 10_000
        from dyngrasp.sim.render import load_panels
        assert len(load_panels(tmp_path / "plots" / "fig2_grasps")) == 9  # 3 gestures x box, sphere, cylinder
    if nb.name == "01_generate_data.ipynb":
        m = json.loads((tmp_path / "metrics" / "data.json").read_text())
        assert m["n_grasps"] == 12 and m["n_gesture_images"] == 10
        for k in ("success_fraction", "card_lift_fraction", "heatmap_best_cell_cm", "failure_reasons"):
            assert k in m
        assert (tmp_path / "figures" / "card_pickup.png").is_file()
        for f in ("fig4c_quality.csv", "fig4e_heatmap.csv", "fig4e_prism.json"):
            assert (tmp_path / "plots" / f).is_file()
        t = json.loads((tmp_path / "timings" / "data.json").read_text())
        assert t["episodes_per_s_per_worker"] > 0 and "episodes_per_s_per_worker" not in m
    if nb.name == "02_train_gsnn.ipynb":
        m = json.loads((tmp_path / "metrics" / "gsnn.json").read_text())
        assert 0 <= m["test_accuracy"] <= 1 and (tmp_path / "models" / "gsnn.pt").is_file()
    if nb.name == "03_train_dgqnn.ipynb":
        m = json.loads((tmp_path / "metrics" / "dgqnn.json").read_text())
        assert {"test_accuracy", "roc_auc", "levers", "onpolicy_rounds", "n_parameters_ensemble"} <= set(m)
        assert m["members"] == 2 and m["n_parameters_ensemble"] == 2 * m["n_parameters"]
        assert (tmp_path / "figures" / "dgqnn_reliability.png").is_file()
        assert "wall_time_s" not in m and json.loads((tmp_path / "timings" / "dgqnn.json").read_text())["wall_time_s"] > 0
        for f in ("dgqnn.pt", "dgqnn_round0.pt", "ablation/paper_input.pt", "ablation/onpolicy_round1.pt"):
            assert (tmp_path / "models" / f).is_file()
        from dyngrasp.datasets import dataset
        rows = dataset.load(tmp_path / "data" / "onpolicy" / "round-1")
        assert set(rows["policy"]) <= {"top", "explore"} and (rows["round"] == 1).all()
        assert (rows["object_id"] >= 1_000_000).all()
    if nb.name == "02_train_gsnn.ipynb":
        m = json.loads((tmp_path / "metrics" / "gsnn.json").read_text())
        assert m["view_cell_m"] == 0.006 and set(m["input_ablation_test_accuracy"]) == {"pooled_depth", "canonical"}
    if nb.name == "07_hardware.ipynb":
        m = json.loads((tmp_path / "metrics" / "hardware_twin.json").read_text())
        assert 0 <= m["success_rate"] <= 1 and m["n_trials"] == 1
        assert set(m["robustness"]) == {"calibration_mm", "hand_strength"}
        assert set(m["robustness"]["hand_strength"]) == {"1", "0.4"}
        for f in ("hardware_twin_robustness.png", "hardware_twin_views.png"):
            assert (tmp_path / "figures" / f).stat().st_size > 10_000
        cal = json.loads((tmp_path / "runs" / "twin" / "calibration.json").read_text())
        assert cal["version"] == 1 and cal["date"] and cal["residuals"]["hand_eye_mm"] < 3
        steps = [json.loads(x)["step"] for x in (tmp_path / "runs" / "twin" / "grasp" / "log.jsonl").read_text().splitlines()]
        assert steps[:4] == ["park", "capture", "plan", "preshape"] and "retreat" in steps
    if nb.name == "04_evaluate.ipynb":
        m = json.loads((tmp_path / "metrics" / "evaluation.json").read_text())
        assert "gesture_rule_agreement" in m and "lever_ablation" in m
        sel = m["planner_selection"]  # the development sets' ours against ours_argmax and ours_round0
        assert sel["n_placements"] == sel["ours"]["n_trials"] == sel["ours_argmax"]["n_trials"] == 2  # ycb_dev, thin_dev
        for c in sel["comparisons"].values():
            assert c["lost"] + c["gained"] <= 2 and isinstance(c["supported"], bool)
        sp = m["draw_spread"]  # the thin set re-planned with one further draw
        assert sp["draws"] == 2 and set(sp["methods"]) == {"ours", "random"}
        assert all(len(v["rates"]) == 2 for by in sp["methods"].values() for v in by.values())
        assert (tmp_path / "plots" / "fig7" / "index.json").is_file()
        assert "planning_time_s" not in m
    if nb.name == "05_q1_comparison.ipynb":
        assert (tmp_path / "plots" / "fig9" / "index.json").is_file()
    if nb.name == "06_figures.ipynb":
        for f in ("fig2_gestures.png", "fig4c_quality_distribution.png", "fig4e_heatmap.png",
                  "fig6_training_curves.png", "fig7_grasps.png", "fig9_q1_comparison.png", "table3.png", "table3.md"):
            assert (tmp_path / "figures" / f).is_file(), f
        assert (tmp_path / "RESULTS.md").read_text() == (REPO / "RESULTS.md").read_text()
