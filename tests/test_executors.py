"""dyngrasp.infra.executors: the local pool and a Dask LocalCluster (or a scheduler address) give the
same shards and datasets, retry a failing item, survive a killed worker and a killed client, and
report what keeps failing."""
import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from functools import partial
from pathlib import Path

import pandas as pd
import pytest

from dyngrasp import config
from dyngrasp.datasets import dataset
from dyngrasp.evaluate import evaluation
from dyngrasp.infra.executors import ExecutorConfig, ShardError, connect, dask_client, disconnect, run_shards
from dyngrasp.evaluate.evaluation import EvalConfig
from dyngrasp.infra import checks
from dyngrasp.infra import io

TINY = dataset.GenConfig(kind="grasp", n_objects=4, grasps_per_object=1, objects_per_shard=2, seed=5, settle_s=0.2)
ONE_PER_SHARD = replace(TINY, objects_per_shard=1)  # 4 shards: a run can be killed between them


@pytest.fixture(scope="module")
def client():
    c = dask_client(ExecutorConfig("dask", 2), quiet=True)
    yield c
    disconnect(c)


@pytest.fixture(scope="module")
def local_set(tmp_path_factory):
    """ONE_PER_SHARD generated in this process: the reference bytes."""
    out = tmp_path_factory.mktemp("local") / "grasps"
    return out, dataset.generate(ONE_PER_SHARD, out, progress=False)


def _shard(out, s):
    return dataset.generate_shard(TINY, Path(out), s)


def _flaky(marker_dir, fail_times, x):
    """Fails the first ``fail_times`` calls for each x (counted in files: calls may run anywhere)."""
    d = Path(marker_dir)
    n = len(list(d.glob(f"{x}-*")))
    (d / f"{x}-{n}").touch()
    if n < fail_times:
        raise ValueError(f"attempt {n} of item {x} fails")
    return x * x


def _dies_once(marker_dir, x):
    """Kills its worker process the first time item 1 runs (a node lost mid-shard)."""
    m = Path(marker_dir) / f"died-{x}"
    if x == 1 and not m.exists():
        m.touch()
        os._exit(1)
    return x + 100


def _dies_on_object(marker_dir, cfg, i):
    """The uniform rows, but the worker dies the first time object 2 is simulated."""
    m = Path(marker_dir) / "died"
    if i == 2 and not m.exists():
        m.touch()
        os._exit(1)
    return dataset.object_rows_uniform(cfg, i)


def _digests(out):
    return {p.name: io.file_sha256(p) for p in sorted(Path(out).glob("shard-*.parquet"))}


def test_dask_writes_the_same_shard_bytes_as_the_local_pool(tmp_path, client):
    local, dask = tmp_path / "local", tmp_path / "dask"
    local.mkdir()
    dask.mkdir()
    assert run_shards(partial(_shard, str(local)), range(TINY.n_shards), ExecutorConfig("local", 0),
                      progress=False) == [(0, 2), (1, 2)]
    assert run_shards(partial(_shard, str(dask)), range(TINY.n_shards), ExecutorConfig("dask", 2), progress=False,
                      client=client) == [(0, 2), (1, 2)]
    assert _digests(local) == _digests(dask) and len(_digests(local)) == 2


def test_a_failing_item_is_retried_then_reported(tmp_path, client):
    for ex, kw in ((ExecutorConfig("local", 0, retries=2), {}), (ExecutorConfig("local", 2, retries=2), {}),
                   (ExecutorConfig("dask", 2, retries=2), {"client": client})):
        d = tmp_path / f"{ex.kind}{ex.workers}"
        d.mkdir()
        assert run_shards(partial(_flaky, str(d), 2), range(3), ex, progress=False, **kw) == [0, 1, 4]
        assert len(list(d.glob("1-*"))) == 3  # two failures, then the success
        d2 = tmp_path / f"{ex.kind}{ex.workers}-always"
        d2.mkdir()
        with pytest.raises(ShardError, match="item 0: ValueError") as e:
            run_shards(partial(_flaky, str(d2), 99), range(2), ex, progress=False, **kw)
        assert [i for i, _ in e.value.failures] == [0, 1]  # every failure listed, none skipped
        assert len(list(d2.glob("0-*"))) == 3  # retried twice


def test_a_killed_worker_loses_nothing(tmp_path, client):
    assert run_shards(partial(_dies_once, str(tmp_path)), range(4), ExecutorConfig("dask", 2), progress=False,
                      client=client) == [100, 101, 102, 103]
    assert (tmp_path / "died-1").exists()


def test_generate_on_dask_writes_the_local_dataset_bytes(tmp_path, client, local_set):
    ref, ref_man = local_set
    out = tmp_path / "grasps"
    man = dataset.generate(ONE_PER_SHARD, out, executor=ExecutorConfig("dask", 2), client=client, progress=False)
    assert man == ref_man and _digests(out) == _digests(ref) and len(_digests(out)) == 4
    # the same through a scheduler address (a cluster started elsewhere, e.g. by dask-jobqueue)
    out2 = tmp_path / "by-address"
    ex = ExecutorConfig("dask", address=client.scheduler.address)
    assert dataset.generate(ONE_PER_SHARD, out2, executor=ex, progress=False) == ref_man
    assert _digests(out2) == _digests(ref)


def test_generate_survives_a_worker_killed_mid_shard(tmp_path, client, local_set):
    ref, ref_man = local_set
    out = tmp_path / "grasps"
    man = dataset.generate(ONE_PER_SHARD, out, executor=ExecutorConfig("dask", 2), client=client, progress=False,
                           object_rows=partial(_dies_on_object, str(tmp_path)))
    assert (tmp_path / "died").exists()  # a worker was lost in shard 2 ...
    # ... and its shard was recomputed, once (the rows' code, a test's object_rows, has its own key)
    assert man["code_key"] != ref_man["code_key"]
    assert {k: v for k, v in man.items() if k != "code_key"} == {k: v for k, v in ref_man.items() if k != "code_key"}
    assert _digests(out) == _digests(ref)
    df = dataset.load(out)
    assert sorted(df["sample"]) == list(range(ONE_PER_SHARD.n_objects)) and not list(out.glob(".*tmp"))


def test_generate_resumes_after_the_client_is_killed(tmp_path, client, local_set):
    ref, ref_man = local_set
    out = tmp_path / "grasps"
    kw = dict(kind="grasp", n_objects=4, grasps_per_object=1, seed=5, settle_s=0.2, objects_per_shard=1)
    assert dataset.GenConfig(**kw) == ONE_PER_SHARD
    code = ("from dyngrasp.datasets import dataset; from dyngrasp.infra.executors import ExecutorConfig; "
            f"dataset.generate(dataset.GenConfig(**{json.dumps(kw)}), {str(out)!r}, "
            "executor=ExecutorConfig('dask', 1), progress=False)")
    env = {**os.environ, "MUJOCO_GL": "egl"}
    proc = subprocess.Popen([sys.executable, "-c", code], env=env, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 240
        while not list(out.glob("shard-*.parquet")) and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the client, its scheduler and workers, at once
        proc.wait()
    written = sorted(p.name for p in out.glob("shard-*.parquet"))
    assert 1 <= len(written) < 4 and not (out / "manifest.json").exists()  # killed mid-run
    kept = {n: io.file_sha256(out / n) for n in written}
    man = dataset.generate(ONE_PER_SHARD, out, executor=ExecutorConfig("dask", 2), client=client, progress=False)
    assert man == ref_man and _digests(out) == _digests(ref)  # nothing lost, nothing duplicated
    assert all(_digests(out)[n] == h for n, h in kept.items()) and not list(out.glob(".*tmp"))


def test_evaluation_trials_on_dask_match_the_local_ones(client, checkpoints):
    c = EvalConfig.from_params(config.load_params())
    cfg = replace(c, trials=2, methods=("centroid",), gen=replace(c.gen, settle_s=0.2),
                  gsnn_checkpoint=str(checkpoints / "gsnn.pt"), dgqnn_checkpoint=str(checkpoints / "dgqnn.pt"))
    srcs = {"thin": evaluation.set_sources("thin")[:1]}
    local, _ = evaluation.evaluate(srcs, cfg, progress=False)
    dask, _ = evaluation.evaluate(srcs, cfg, progress=False, executor=ExecutorConfig("dask", 2), client=client)
    times = [k for k in local.columns if "time" in k]
    pd.testing.assert_frame_equal(local.drop(columns=times), dask.drop(columns=times))
    assert len(local) == 2


def test_connect_is_none_for_the_local_pool():
    assert connect(ExecutorConfig("local", 2)) is None
    disconnect(None)


def test_executor_params_are_checked():
    p = config.load_params()
    assert ExecutorConfig.from_params(p, 2) == ExecutorConfig("local", 2, "", 2)
    with pytest.raises(checks.ParamsError, match="unknown executor"):
        ExecutorConfig.from_params({**p, "executor": {"kind": "slurm"}}, 2)
    with pytest.raises(checks.ParamsError, match="unknown keys"):
        ExecutorConfig.from_params({**p, "executor": {"kind": "dask", "workers": 4}}, 2)
    with pytest.raises(checks.ParamsError, match="tcp://"):
        config.validate({**p, "executor": {"kind": "dask", "address": "node7:8786"}})


def test_slurm_job_script_runs_single_threaded_headless_workers(capsys):
    from dyngrasp.infra import executors

    assert executors.main(["slurm", "--jobs", "8", "--cores", "16", "--memory", "32GB", "--walltime", "04:00:00",
                           "--queue", "cpu", "--venv", "/shared/dyngrasp/.venv", "--dry-run"]) == 0
    script = capsys.readouterr().out
    for line in ("#SBATCH -p cpu", "#SBATCH --cpus-per-task=16", "#SBATCH -t 04:00:00", "export MUJOCO_GL=egl",
                 "export DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False", "source /shared/dyngrasp/.venv/bin/activate",
                 "--nthreads 1", "--nworkers 16"):
        assert line in script, line
    with pytest.raises(SystemExit):
        executors.main(["slurm", "--jobs", "8", "--cores", "16", "--memory", "32GB", "--walltime", "4h"])
    with pytest.raises(ValueError, match="cores"):
        executors.slurm_cluster(1, 0, "4GB", "01:00:00")


def test_executor_config_is_checked():
    with pytest.raises(ValueError, match="unknown executor"):
        ExecutorConfig("slurm")
    with pytest.raises(ValueError, match="tcp://"):
        ExecutorConfig("dask", address="host:8786")
    with pytest.raises(ValueError, match="Dask scheduler"):
        ExecutorConfig("local", address="tcp://h:8786")
    with pytest.raises(ValueError, match="workers >= 1"):
        ExecutorConfig("dask", 0)


def test_scaling_benchmark_prints_its_metric_line(tmp_path, capsys):
    import importlib.util

    spec = importlib.util.spec_from_file_location("scaling", Path(__file__).parents[1] / "benchmarks" / "scaling.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = tmp_path / "scaling.json"
    assert mod.main(["--shards", "2", "--objects-per-shard", "1", "--repeats", "1", "--out", str(out)]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    keys = [kv.split("=")[0] for kv in last.split()]
    assert keys == ["local_episodes_per_s", "dask_episodes_per_s", "dask_overhead"]
    t = json.loads(out.read_text())
    assert t["byte_identical"] and t["local_episodes_per_s"] > 0 and "cpu" in t
    assert float(last.split()[2].split("=")[1]) == pytest.approx(t["dask_overhead"], abs=1e-4)
