"""dyngrasp.sim.episode.mjwarp: MuJoCo Warp episodes agree with the CPU episode (on Warp's CPU device here, a
handful of worlds), keep its push forces and its checks, and write datasets that never mix with
CPU ones. Skipped without the gpu extra (`make gpu`; .ci/run installs it)."""
from dataclasses import replace

import numpy as np
import pytest

from dyngrasp import config
from dyngrasp.datasets import dataset
from dyngrasp.datasets import mjwarp as warp_data
from dyngrasp.sim.episode import mjwarp
from dyngrasp.datasets.dataset import GenConfig

pytest.importorskip("mujoco_warp")

CFG = replace(GenConfig.from_params(config.load_params(), "grasp", n_objects=2, seed=77), grasps_per_object=4)


@pytest.fixture(scope="module")
def pair():
    """Object 1 of CFG (a sphere): its 4 grasps on the CPU and as one MJWarp batch."""
    return dataset.object_rows_uniform(CFG, 1), warp_data.object_rows(CFG, 1, device="cpu")


def test_mjwarp_labels_agree_with_the_cpu_episode(pair):
    cpu, warp = pair
    assert [r["sample"] for r in warp] == [r["sample"] for r in cpu]
    for c, w in zip(cpu, warp):  # the same draws: action, randomisation, push forces
        assert [c[k] for k in ("x", "y", "z", "psi", "theta", "phi", "q", "friction_scale")] == \
               [w[k] for k in ("x", "y", "z", "psi", "theta", "phi", "q", "friction_scale")]
        assert np.array_equal(c["push_forces"], w["push_forces"])
    agree = [c["success"] == w["success"] for c, w in zip(cpu, warp)]
    assert sum(agree) >= 3, [(c["failure"], w["failure"]) for c, w in zip(cpu, warp)]
    assert any(c["success"] for c in cpu)  # the sample has a held grasp to compare
    for c, w in zip(cpu, warp):
        if c["success"] and w["success"]:
            assert abs(c["Q"] - w["Q"]) < 0.05  # float32 against float64, same physics
            assert c["n_steps"] == w["n_steps"]  # the same phase schedule, to the step


def test_masked_worlds_leave_the_batch_with_their_own_outcome(pair):
    """An infeasible pre-grasp and a grasp that misses share a batch with one that holds."""
    ps = dataset.place_sample(CFG, 1)
    state = dataset.physics_state(ps.scene, ps.data)
    held = [r for r in pair[0] if r["success"]][0]
    a_held = [held[k] for k in ("x", "y", "z", "psi", "theta", "phi", "q")]
    a_miss = list(a_held)
    a_miss[0] += 0.25  # 25 cm beside the object: nothing to lift
    a_inside = list(a_held)
    a_inside[2] = -0.2  # the pre-grasp pose inside the table
    rngs = [np.random.default_rng([CFG.seed, 1, held["grasp"] + 1]) for _ in range(3)]
    for r in rngs:  # the action and randomisation draws come first, as in the dataset
        CFG.action_space.sample(r, ps.est.phi0)
    from dyngrasp.sim.episode.cpu import Randomization

    rnds = [Randomization.draw(r, CFG.randomization) for r in rngs]
    res = mjwarp.run_batch(ps.scene, state, ps.est.centroid, ps.label, [a_held, a_miss, a_inside], rngs, CFG.episode,
                        rnds, device="cpu")
    assert res[0].success and res[1].failure == "not_lifted" and res[2].failure == "infeasible_pregrasp"
    assert res[2].n_steps == 0 and res[1].n_steps < res[0].n_steps
    assert res[0].Q == pytest.approx(held["Q"], abs=0.05)
    with pytest.raises(ValueError, match="generators"):
        mjwarp.run_batch(ps.scene, state, ps.est.centroid, ps.label, [a_held], [], CFG.episode)


def test_a_mjwarp_dataset_has_its_own_hash_and_the_cpu_columns(tmp_path):
    small = replace(CFG, n_objects=1, grasps_per_object=2)
    with pytest.raises(ValueError, match="dyngrasp.datasets.mjwarp.generate"):
        dataset.generate(replace(small, backend="mjwarp"), tmp_path / "x", progress=False)
    man = warp_data.generate(small, tmp_path / "warp", progress=False)
    assert man["params_hash"] == replace(small, backend="mjwarp").hash() != small.hash()
    cpu = dataset.load(dataset.generate(small, tmp_path / "cpu", progress=False) and tmp_path / "cpu")
    warp = dataset.load(tmp_path / "warp")
    assert list(warp.columns) == list(cpu.columns) and len(warp) == len(cpu) == 2
    assert (warp["depth"] == cpu["depth"]).all()  # the same object, placement and image
    with pytest.raises(ValueError, match="backend"):
        replace(small, backend="jax")


def test_the_equivalence_benchmark_writes_its_metrics(tmp_path):
    import importlib.util
    import json
    from pathlib import Path

    spec = importlib.util.spec_from_file_location(
        "gpu_equivalence", Path(__file__).parents[1] / "benchmarks" / "gpu_equivalence.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = tmp_path / "gpu_equivalence.json"
    argv = ["--objects", "1", "--grasps", "2", "--device", "cpu", "--cache", str(tmp_path / "cache"),
            "--out", str(out), "--timings", str(tmp_path / "t.json"), "--figure", str(tmp_path / "fig.png")]
    assert mod.main(argv) == 0
    m = json.loads(out.read_text())
    assert m["n_episodes"] == 2 and 0.0 <= m["success_agreement"] <= 1.0 and "q_correlation" in m
    assert m["gpu_episodes_per_s"] is None and m["push_forces_identical"]  # Warp's CPU device is no GPU
    t = json.loads((tmp_path / "t.json").read_text())
    assert t["gpu_episodes_per_s"] is None and t["paper_grasps_s_gpu"] is None and t["cpu_episodes_per_s"] > 0
    assert (tmp_path / "fig.png").is_file() and (tmp_path / "gpu_equivalence_episodes.csv").is_file()
    cached = sorted((tmp_path / "cache").rglob("object-*.json"))
    assert len(cached) == 1
    assert mod.main(argv) == 0 and json.loads(out.read_text())["success_agreement"] == m["success_agreement"]
