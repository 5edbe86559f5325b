"""Where the shards of a long run are computed: this machine's process pool, or a Dask cluster.

:func:`run_shards` maps a module-level function over a list of work items (dataset shards,
evaluation trials) and returns the results in input order, whatever ran them:

* ``kind = "local"``: ``workers`` <= 1 runs in this process, more uses a spawned process pool
  (what the pipeline does by default);
* ``kind = "dask"``: a ``dask.distributed`` cluster: the scheduler at ``address``
  (``tcp://host:8786``, e.g. started by ``dask-jobqueue`` on a SLURM or PBS cluster), or, with no
  address, a ``LocalCluster`` of ``workers`` single-threaded worker processes. The dashboard link
  is printed when the client connects. A failing item is retried ``retries`` times; a worker
  that dies mid-item has its item rescheduled on another (Dask's ``allowed-failures``).

Items that still fail are never skipped: :class:`ShardError` lists every one with its error,
after the others have finished (their results are kept by the caller's own files, e.g. the
dataset's atomic shard files, so a re-run resumes). Each item must build everything it needs
(an ``MjModel`` from its object parameters) in the worker: ``MjSpec`` does not pickle.
"""
from __future__ import annotations

import os
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from multiprocessing import get_context

from .progress import bar as progress_bar

KINDS = ("local", "dask")


@dataclass(frozen=True)
class ExecutorConfig:
    kind: str = "local"
    workers: int = 0  # local: processes (0 or 1: this process); dask without address: LocalCluster workers
    address: str = ""  # dask: a running scheduler ("tcp://host:8786"); "": start a LocalCluster
    retries: int = 2  # times a failing item is retried before it is reported

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"unknown executor {self.kind!r}; expected one of {', '.join(KINDS)}")
        for k in ("workers", "retries"):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise ValueError(f"executor {k} must be a non-negative integer, got {v!r}")
        if self.address and self.kind != "dask":
            raise ValueError("an executor address is a Dask scheduler's: use kind 'dask'")
        if self.address and not self.address.startswith(("tcp://", "tls://", "inproc://", "ucx://")):
            raise ValueError(f"Dask scheduler address {self.address!r} must look like tcp://host:8786")
        if self.kind == "dask" and not self.address and self.workers < 1:
            raise ValueError("a Dask LocalCluster needs workers >= 1 (or give a scheduler address)")


class ShardError(RuntimeError):
    """Items that kept failing after their retries: ``failures`` is [(index, error text)]."""

    def __init__(self, failures: list[tuple[int, str]]):
        self.failures = failures
        lines = "; ".join(f"item {i}: {e}" for i, e in failures[:10])
        more = f" (and {len(failures) - 10} more)" if len(failures) > 10 else ""
        super().__init__(f"{len(failures)} item(s) failed after their retries: {lines}{more}")


def _init():
    os.environ.setdefault("MUJOCO_GL", "egl")


def _local(fn, items, cfg: ExecutorConfig, tick) -> list:
    results, failures = [None] * len(items), []
    if cfg.workers <= 1 or len(items) <= 1:
        for i, x in enumerate(items):
            for attempt in range(cfg.retries + 1):
                try:
                    results[i] = fn(x)
                    break
                except Exception as exc:  # noqa: BLE001 (reported below, never skipped)
                    if attempt == cfg.retries:
                        failures.append((i, f"{type(exc).__name__}: {exc}"))
            tick()
        return results, failures
    with ProcessPoolExecutor(max_workers=min(cfg.workers, len(items)), mp_context=get_context("spawn"),
                             initializer=_init) as ex:
        tries = {i: 0 for i in range(len(items))}
        pending = {ex.submit(fn, x): i for i, x in enumerate(items)}
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for f in done:
                i = pending.pop(f)
                exc = f.exception()
                if exc is None:
                    results[i] = f.result()
                    tick()
                elif tries[i] < cfg.retries:
                    tries[i] += 1
                    pending[ex.submit(fn, items[i])] = i
                else:
                    failures.append((i, f"{type(exc).__name__}: {exc}"))
                    tick()
    return results, failures


def dask_client(cfg: ExecutorConfig, quiet: bool = False):
    """A ``distributed.Client`` for ``cfg`` (the caller closes it, and its LocalCluster)."""
    import dask
    from distributed import Client, LocalCluster

    _init()  # spawned workers inherit the rendering backend
    if cfg.address:
        client = Client(cfg.address)
    else:
        # the workers' statistical profiler samples every thread every 10 ms: on CPU-bound shards it
        # cost about a tenth of the throughput here (benchmarks/scaling.py); a LocalCluster's workers
        # inherit this setting, a remote cluster's workers keep their own configuration
        with dask.config.set({"distributed.worker.profile.enabled": False}):
            cluster = LocalCluster(n_workers=cfg.workers, threads_per_worker=1, processes=True,
                                   dashboard_address=":0")
        client = Client(cluster)
    if not quiet:
        print(f"Dask: {len(client.scheduler_info()['workers'])} workers, dashboard {client.dashboard_link}")
    return client


def _dask(fn, items, cfg: ExecutorConfig, tick, client=None) -> list:
    from distributed import as_completed

    own = client is None
    client = client or dask_client(cfg)
    try:
        futures = client.map(fn, items, retries=cfg.retries, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        results, failures = [None] * len(items), []
        for f in as_completed(futures):
            i = index[f.key]
            if f.status == "finished":
                results[i] = f.result()
            else:
                exc = f.exception()
                failures.append((i, f"{type(exc).__name__}: {exc}"))
            tick()
        return results, failures
    finally:
        if own:
            cluster = getattr(client, "cluster", None)
            client.close()
            if cluster is not None:
                cluster.close()


def run_shards(fn, items, cfg: ExecutorConfig = ExecutorConfig(), desc: str | None = None, progress: bool = True,
               unit: str = "shard", client=None) -> list:
    """``[fn(x) for x in items]`` on ``cfg``'s executor, in input order, with a progress bar over
    completed items; :class:`ShardError` if any item failed after its retries. ``client``: an
    open ``distributed.Client`` to reuse (kind "dask")."""
    items = list(items)
    b = progress_bar(total=len(items), desc=desc, progress=progress, unit=unit)
    try:
        if cfg.kind == "dask":
            results, failures = _dask(fn, items, cfg, lambda: b.update(1), client)
        else:
            results, failures = _local(fn, items, cfg, lambda: b.update(1))
    finally:
        b.close()
    if failures:
        raise ShardError(sorted(failures))
    return results
