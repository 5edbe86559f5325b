"""dyngrasp.executors: the local pool and a Dask LocalCluster give the same shards, retry a
failing item, survive a killed worker and report what keeps failing."""
import os
from functools import partial
from pathlib import Path

import pytest

from dyngrasp import dataset
from dyngrasp.executors import ExecutorConfig, ShardError, dask_client, run_shards

TINY = dataset.GenConfig(kind="grasp", n_objects=4, grasps_per_object=1, objects_per_shard=2, seed=5, settle_s=0.2)


@pytest.fixture(scope="module")
def client():
    c = dask_client(ExecutorConfig("dask", 2), quiet=True)
    yield c
    cluster = c.cluster
    c.close()
    cluster.close()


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


def _digests(out):
    return {p.name: dataset.file_sha256(p) for p in sorted(Path(out).glob("shard-*.parquet"))}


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


def test_executor_config_is_checked():
    with pytest.raises(ValueError, match="unknown executor"):
        ExecutorConfig("slurm")
    with pytest.raises(ValueError, match="tcp://"):
        ExecutorConfig("dask", address="host:8786")
    with pytest.raises(ValueError, match="Dask scheduler"):
        ExecutorConfig("local", address="tcp://h:8786")
    with pytest.raises(ValueError, match="workers >= 1"):
        ExecutorConfig("dask", 0)
