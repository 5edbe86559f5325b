"""End-to-end: `dvc repro` of the whole pipeline on the smoke profile, in a temporary copy."""
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_dvc_repro_tiny(tmp_path):
    if shutil.which("git") is None:
        pytest.skip("git not installed")
    from dyngrasp.config import profiles

    copy = profiles.prepare("smoke", tmp_path / "repo", REPO)  # the smoke profile, as `make repro PROFILE=smoke`
    env = dict(os.environ)
    venv_bin = str(Path(sys.executable).parent)
    env["PATH"] = venv_bin + os.pathsep + env.get("PATH", "")
    env["PYTHONPATH"] = str(copy)  # the copy's library, not the checkout's
    env.setdefault("MUJOCO_GL", "egl")
    r = subprocess.run([os.path.join(venv_bin, "dvc"), "repro"], cwd=copy, env=env,
                       capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    lock = yaml.safe_load((copy / "dvc.lock").read_text())
    assert {"world", "hand", "generate_data", "train_gsnn", "train_dgqnn", "planner_benchmark", "evaluate",
            "q1_comparison", "figures"} <= set(lock["stages"])
    b = json.loads((copy / "timings" / "planner_benchmark.json").read_text())
    assert {"median_s", "p95_s", "breakdown", "static_median_s"} <= set(b) and b["dgqnn_members"] == 2
    h = json.loads((copy / "metrics" / "hand.json").read_text())
    assert h["label_agreement_n"] == 2 and 0.0 <= h["plausible_success_fraction"] <= 1.0
    ev = json.loads((copy / "metrics" / "evaluation.json").read_text())
    assert ev["ycb_trials"] == 1 and 0.0 <= ev["ycb_success_rate"] <= 1.0
    q = json.loads((copy / "metrics" / "q1.json").read_text())
    assert q["q1_ours_mean"] >= 0.0 and "static_force_closure_rate" in q
    for f in ("fig7_grasps.png", "table3.png", "table3.md", "fig9_q1_comparison.png", "fig2_gestures.png",
              "fig4e_heatmap.png", "fig6_training_curves.png"):
        assert (copy / "figures" / f).is_file(), f
    # RESULTS.md is generated from the run's metric files, and every number in it equals its key
    from test_results import check_results

    assert check_results((copy / "RESULTS.md").read_text(), copy) >= 10
    d = json.loads((copy / "metrics" / "data.json").read_text())
    assert d["n_grasps"] == 12 and d["n_gesture_images"] == 12
    m = json.loads((copy / "metrics" / "world.json").read_text())
    assert m["perception"]["n_objects"] == 4
    for f in ("fig2_gestures.png", "world_depth.png"):
        assert (copy / "figures" / f).is_file()
    r = subprocess.run([os.path.join(venv_bin, "dvc"), "status"], cwd=copy, env=env,
                       capture_output=True, text=True)
    assert "up to date" in r.stdout, r.stdout
    # a re-run with the same parameters leaves the result metrics (and their hashes in dvc.lock) unchanged
    before = {f.name: f.read_bytes() for f in (copy / "metrics").glob("*.json")}
    snap = tmp_path / "before"  # the run as it was, for the re-run checker below
    for d in ("metrics", "timings"):
        shutil.copytree(copy / d, snap / d)
    shutil.copy(copy / "dvc.lock", snap / "dvc.lock")
    r = subprocess.run([os.path.join(venv_bin, "dvc"), "repro", "-f", "-s", "train_gsnn"], cwd=copy, env=env,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    after = {f.name: f.read_bytes() for f in (copy / "metrics").glob("*.json")}
    assert after == before, [k for k in before if before[k] != after.get(k)]
    # the re-run checker (make check) judges the smoke run and its re-run claim by claim: all the same
    from dyngrasp.review import compare

    judged = compare.compare(compare.Run(snap), compare.Run(copy))
    assert {o.verdict for o in judged} <= {compare.SAME, compare.MISSING}, [
        (o.claim.label, o.verdict) for o in judged if o.verdict not in (compare.SAME, compare.MISSING)]
    assert sum(o.verdict == compare.SAME for o in judged) >= 20
    # the same stage pointed at a Dask LocalCluster by the executor param writes the same dataset bytes
    manifests = {k: (copy / "data" / k / "manifest.json").read_bytes() for k in ("grasps", "gestures")}
    params = yaml.safe_load((copy / "params.yaml").read_text())
    params["executor"]["kind"] = "dask"
    (copy / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    r = subprocess.run([os.path.join(venv_bin, "dvc"), "repro", "-s", "generate_data"], cwd=copy, env=env,
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    assert "Dask: 2 workers, dashboard" in (copy / "reports" / "01_generate_data.ipynb").read_text()
    from dyngrasp.datasets import dataset

    for k, before_man in manifests.items():
        assert (copy / "data" / k / "manifest.json").read_bytes() == before_man, k
        assert dataset.verify(copy / "data" / k), k
    assert json.loads((copy / "metrics" / "data.json").read_text()) == json.loads(before["data.json"])
