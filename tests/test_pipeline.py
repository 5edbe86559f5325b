"""End-to-end: `dvc repro` of the whole pipeline on tiny parameters, in a temporary copy."""
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]


def _project_files() -> list[str]:
    out = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
                         cwd=REPO, check=True, capture_output=True, text=True).stdout
    return [f for f in out.split("\0") if f and (REPO / f).is_file()]


@pytest.mark.slow
def test_dvc_repro_tiny(tmp_path):
    if shutil.which("git") is None:
        pytest.skip("git not installed")
    copy = tmp_path / "repo"
    for f in _project_files():
        dst = copy / f
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(REPO / f, dst)
    # tiny parameters
    params = yaml.safe_load((copy / "params.yaml").read_text())
    params["world"]["n_perception_objects"] = 4
    params["world"]["settle_s"] = 0.2
    params["data"].update(n_grasp_objects=6, grasps_per_object=2, n_gesture_images=12, n_workers=2,
                          objects_per_shard=3, heatmap_step_m=0.03, heatmap_trials=1, card_trials=4)
    params["evaluate"].update(trials=1, max_objects=1, static_samples=20, static_anneal=10, n_workers=2,
                              methods=["ours", "random", "static"])
    params["q1"].update(prism_trials=1, mu=[0.3, 0.8])
    params["train"]["gsnn"].update(epochs=2)
    params["train"]["dgqnn"].update(epochs=2, members=2)
    params["train"]["dgqnn_table2"].update(epochs=1)
    params["train"]["onpolicy"].update(rounds=1, n_objects=2, grasps_per_object=2, n_top=1)
    params["planner_benchmark"].update(plans=2, objects=1, static_plans=1)
    params["hand_study"].update(n_shapes=1, n_ycb=1, per_object=1, agreement_episodes=2, card_placements=1,
                                card_actions=2, prism_actions=2, n_workers=0)
    (copy / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    for p in ("dvc.lock",):
        (copy / p).unlink(missing_ok=True)
    env = dict(os.environ)
    venv_bin = str(Path(sys.executable).parent)
    env["PATH"] = venv_bin + os.pathsep + env.get("PATH", "")
    env["PYTHONPATH"] = str(copy)  # the copy's library, not the checkout's
    env.setdefault("MUJOCO_GL", "egl")
    subprocess.run(["git", "init", "-q"], cwd=copy, check=True)
    r = subprocess.run([os.path.join(venv_bin, "dvc"), "repro"], cwd=copy, env=env,
                       capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    lock = yaml.safe_load((copy / "dvc.lock").read_text())
    assert {"world", "hand", "generate_data", "train_gsnn", "train_dgqnn", "planner_benchmark", "evaluate",
            "q1_comparison"} <= set(lock["stages"])
    b = json.loads((copy / "metrics" / "planner_benchmark.json").read_text())
    assert {"median_s", "p95_s", "breakdown", "static_median_s"} <= set(b) and b["dgqnn_members"] == 2
    h = json.loads((copy / "metrics" / "hand.json").read_text())
    assert h["label_agreement_n"] == 2 and 0.0 <= h["plausible_success_fraction"] <= 1.0
    ev = json.loads((copy / "metrics" / "evaluation.json").read_text())
    assert ev["ycb_trials"] == 1 and 0.0 <= ev["ycb_success_rate"] <= 1.0
    q = json.loads((copy / "metrics" / "q1.json").read_text())
    assert q["q1_ours_mean"] >= 0.0 and "static_force_closure_rate" in q
    for f in ("fig7_grasps.png", "table3.png", "table3.md", "fig9_q1_comparison.png"):
        assert (copy / "figures" / f).is_file(), f
    d = json.loads((copy / "metrics" / "data.json").read_text())
    assert d["n_grasps"] == 12 and d["n_gesture_images"] == 12
    m = json.loads((copy / "metrics" / "world.json").read_text())
    assert m["perception"]["n_objects"] == 4
    for f in ("fig2_gestures.png", "world_depth.png"):
        assert (copy / "figures" / f).is_file()
    r = subprocess.run([os.path.join(venv_bin, "dvc"), "status"], cwd=copy, env=env,
                       capture_output=True, text=True)
    assert "up to date" in r.stdout, r.stdout
