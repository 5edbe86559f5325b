"""Parameter profiles: merged overrides, validated, run in a copy of the project."""
import pytest
import yaml

from dyngrasp.config import profiles
from dyngrasp.infra.checks import ParamsError


def test_profiles_are_smoke_default_paper():
    assert set(profiles.available()) == {"default", "smoke", "paper"}


def test_each_profile_validates_and_differs_where_it_says():
    default = profiles.params_for("default")
    smoke, paper = profiles.params_for("smoke"), profiles.params_for("paper")
    assert smoke["data"]["n_grasp_objects"] < default["data"]["n_grasp_objects"] < paper["data"]["n_grasp_objects"]
    assert paper["data"]["n_grasp_objects"] * paper["data"]["grasps_per_object"] == 300_000  # the paper's scale
    assert paper["data"]["n_gesture_images"] == 60_000
    assert paper["data"]["heatmap_step_m"] == 0.002 and paper["data"]["heatmap_trials"] == 20
    # untouched keys keep the default
    assert paper["scene"] == default["scene"] and smoke["episode"] == default["episode"]


def test_an_override_of_an_unknown_key_is_an_error():
    with pytest.raises(ParamsError, match="data.n_grasps"):
        profiles.merge({"data": {"n_grasp_objects": 1}}, {"data": {"n_grasps": 2}})
    with pytest.raises(ParamsError, match="unknown profile"):
        profiles.params_for("huge")


def test_a_bad_override_value_is_rejected(tmp_path, repo_root):
    (tmp_path / "profiles").mkdir()
    (tmp_path / "params.yaml").write_text((repo_root / "params.yaml").read_text())
    (tmp_path / "profiles" / "bad.yaml").write_text("data: {n_grasp_objects: -3}\n")
    with pytest.raises(ParamsError):
        profiles.params_for("bad", tmp_path)


def test_prepare_copies_the_project_with_the_profile_params(tmp_path, repo_root):
    dest = profiles.prepare("smoke", tmp_path / "smoke", repo_root)
    p = yaml.safe_load((dest / "params.yaml").read_text())
    assert p == profiles.params_for("smoke")
    assert (dest / "dvc.yaml").is_file() and (dest / ".git").exists() and not (dest / "dvc.lock").exists()
    assert (dest / "models" / "gsnn.pt").is_file()  # committed checkpoints travel with the copy


def measured_run():
    """Stage times, data rates and the DGQNN stage's split of a made-up default run."""
    stage_s = {"world": 20.0, "hand": 900.0, "generate_data": 1000.0, "train_gsnn": 100.0, "train_dgqnn": 600.0,
               "planner_benchmark": 30.0, "evaluate": 800.0, "q1_comparison": 40.0, "hardware_twin": 500.0}
    data_t = {"grasp_worker_s": 2000.0, "grasp_rows": 20000, "gesture_worker_s": 1500.0, "gesture_rows": 15000,
              "episodes_per_s_per_worker": 10.0, "grasp_generation_this_run_s": 0.0,
              "gesture_generation_this_run_s": 0.0}
    dgqnn_t = {"onpolicy_generation_s": [200.0], "onpolicy_retrain_s": [100.0]}
    return stage_s, data_t, dgqnn_t


def test_paper_estimate_scales_generation_and_training():
    default, paper = profiles.params_for("default"), profiles.params_for("paper")
    stage_s, data_t, dgqnn_t = measured_run()
    est = profiles.estimate_paper_s(stage_s, data_t, default, paper, dgqnn_t)
    assert set(est) == set(stage_s)  # every stage is estimated
    for k in ("world", "hand", "planner_benchmark", "evaluate", "q1_comparison"):
        assert est[k] == stage_s[k]  # independent of the profile's parameters
    h0, h1 = default["hardware_twin"], paper["hardware_twin"]
    assert est["hardware_twin"] == pytest.approx(500.0 * h1["placements"] / h0["placements"])  # same objects
    assert est["train_gsnn"] == pytest.approx(400.0)
    # uniform training x 15 (grasps); on-policy episodes x 15 (objects); re-training x all its rows
    o0, o1 = default["train"]["onpolicy"], {**default["train"]["onpolicy"], **paper["train"]["onpolicy"]}
    r0 = o0["rounds"] * o0["n_objects"] * o0["grasps_per_object"]
    r1 = o1["rounds"] * o1["n_objects"] * o1["grasps_per_object"]
    assert est["train_dgqnn"] == pytest.approx(300.0 * 15 + 200.0 * r1 / r0 + 100.0 * (300_000 + r1) / (20_000 + r0))
    # 300k grasps at 0.1 worker-s each + 60k images at 0.1 + 961 x 20 heat-map episodes at 0.1, on 2 workers
    heat0 = 13 * 13 * 10 / 10.0 / 2
    assert est["generate_data"] == pytest.approx(1000.0 - heat0 + (30000 + 6000 + 1922) / 2)


def test_cluster_estimate_spreads_only_the_simulation_shards():
    default, paper = profiles.params_for("default"), profiles.params_for("paper")
    stage_s, data_t, dgqnn_t = measured_run()
    here = profiles.estimate_paper_s(stage_s, data_t, default, paper, dgqnn_t)
    at = {n: profiles.estimate_on_workers_s(stage_s, data_t, default, paper, dgqnn_t, n_workers=n)
          for n in (2, 16, 256, 10_000)}
    for k in ("world", "hand", "train_gsnn", "planner_benchmark", "evaluate", "q1_comparison", "hardware_twin"):
        assert at[256][k] == here[k]  # not spread: as on this machine
    assert at[2]["generate_data"] == pytest.approx(here["generate_data"], rel=1e-3)  # 2 workers: the same, up to waves
    assert at[2]["train_dgqnn"] == pytest.approx(here["train_dgqnn"])
    for k in ("generate_data", "train_dgqnn"):
        assert at[2][k] > at[16][k] > at[256][k] >= at[10_000][k]
    # 10,000 workers: every shard in one wave; what is left is the fixed part and one shard per part
    fixed = 1000.0 - 13 * 13 * 10 / 10.0 / 2
    shard = 30000 / 1200 + 6000 / 240 + 1922 / 961
    assert at[10_000]["generate_data"] == pytest.approx(fixed + shard)
    slower = profiles.estimate_on_workers_s(stage_s, data_t, default, paper, dgqnn_t, n_workers=256, overhead=0.1)
    assert slower["generate_data"] - fixed == pytest.approx(1.1 * (at[256]["generate_data"] - fixed))
    for bad in (0, -3, 2.5, True):
        with pytest.raises(ValueError, match="n_workers"):
            profiles.estimate_on_workers_s(stage_s, data_t, default, paper, dgqnn_t, n_workers=bad)


def test_an_existing_run_keeps_its_lock_and_outputs(tmp_path, repo_root):
    dest = profiles.prepare("smoke", tmp_path / "smoke", repo_root)
    (dest / "dvc.lock").write_text("schema: '2.0'\nstages: {}\n")
    (dest / "metrics" / "gsnn.json").write_text('{"test_accuracy": 0.5}\n')  # this run's own output
    (dest / "notebooks" / "02_train_gsnn.ipynb").write_text("stale")
    profiles.prepare("smoke", dest, repo_root)
    assert (dest / "dvc.lock").read_text().startswith("schema")  # resumable
    assert (dest / "metrics" / "gsnn.json").read_text() == '{"test_accuracy": 0.5}\n'
    assert (dest / "notebooks" / "02_train_gsnn.ipynb").read_text() != "stale"  # sources refreshed
    assert "metrics/gsnn.json" in profiles.stage_outputs(repo_root)
