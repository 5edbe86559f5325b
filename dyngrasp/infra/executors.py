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

:func:`slurm_cluster` (``python -m dyngrasp.infra.executors slurm``) starts workers as SLURM jobs
with ``dask-jobqueue`` and prints the scheduler address to put in ``params.yaml``.

Items that still fail are never skipped: :class:`ShardError` lists every one with its error,
after the others have finished (their results are kept by the caller's own files, e.g. the
dataset's atomic shard files, so a re-run resumes). Each item must build everything it needs
(an ``MjModel`` from its object parameters) in the worker: ``MjSpec`` does not pickle.
"""
from __future__ import annotations

import os
import sys
from concurrent.futures import FIRST_COMPLETED, wait
from dataclasses import dataclass

from dyngrasp.infra.parallel import pool
from dyngrasp.infra.progress import bar as progress_bar
from dyngrasp.infra.checks import ParamsError

KINDS = ("local", "dask")
EXECUTOR_KEYS = ("kind", "address", "retries")  # params section executor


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

    @classmethod
    def from_params(cls, params: dict, workers: int, src: str = "params") -> "ExecutorConfig":
        """Where a stage's shards run: params ``executor`` (kind, address, retries; absent: this
        machine's processes) with the stage's own ``n_workers``."""
        ex = params.get("executor") or {}
        if not isinstance(ex, dict):
            raise ParamsError(f"{src}: executor must be a section")
        unknown = sorted(set(ex) - set(EXECUTOR_KEYS))
        if unknown:
            raise ParamsError(f"{src}: executor has unknown keys {unknown}; expected {', '.join(EXECUTOR_KEYS)}")
        try:
            return cls(kind=ex.get("kind", "local"), workers=workers, address=ex.get("address") or "",
                       retries=ex.get("retries", 2))
        except ValueError as exc:
            raise ParamsError(f"{src}: executor: {exc}") from exc


class ShardError(RuntimeError):
    """Items that kept failing after their retries: ``failures`` is [(index, error text)]."""

    def __init__(self, failures: list[tuple[int, str]]):
        self.failures = failures
        lines = "; ".join(f"item {i}: {e}" for i, e in failures[:10])
        more = f" (and {len(failures) - 10} more)" if len(failures) > 10 else ""
        super().__init__(f"{len(failures)} item(s) failed after their retries: {lines}{more}")


def _local(fn, items, cfg: ExecutorConfig, take) -> list:
    failures = []
    if cfg.workers <= 1 or len(items) <= 1:
        for i, x in enumerate(items):
            for attempt in range(cfg.retries + 1):
                try:
                    r = fn(x)
                except Exception as exc:  # noqa: BLE001 (reported below, never skipped)
                    if attempt == cfg.retries:
                        failures.append((i, f"{type(exc).__name__}: {exc}"))
                        take(i, None, False)
                else:
                    take(i, r, True)
                    break
        return failures
    with pool(min(cfg.workers, len(items))) as ex:
        tries = {i: 0 for i in range(len(items))}
        pending = {ex.submit(fn, x): i for i, x in enumerate(items)}
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for f in done:
                i = pending.pop(f)
                exc = f.exception()
                if exc is None:
                    take(i, f.result(), True)
                elif tries[i] < cfg.retries:
                    tries[i] += 1
                    pending[ex.submit(fn, items[i])] = i
                else:
                    failures.append((i, f"{type(exc).__name__}: {exc}"))
                    take(i, None, False)
    return failures


def dask_client(cfg: ExecutorConfig, quiet: bool = False):
    """A ``distributed.Client`` for ``cfg`` (the caller closes it, and its LocalCluster)."""
    import dask
    from distributed import Client, LocalCluster

    os.environ.setdefault("MUJOCO_GL", "egl")  # a LocalCluster's spawned workers inherit it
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


def connect(cfg: ExecutorConfig, quiet: bool = False):
    """What a run that makes several :func:`run_shards` calls holds open: a ``distributed.Client``
    for kind "dask" (a LocalCluster is started once, its dashboard printed), None for "local".
    Close it with :func:`disconnect`."""
    return dask_client(cfg, quiet) if cfg.kind == "dask" else None


def disconnect(client) -> None:
    """Close a client of :func:`connect` and the LocalCluster it started (None: nothing)."""
    if client is None:
        return
    cluster = getattr(client, "cluster", None)
    client.close()
    if cluster is not None:
        cluster.close()


def _dask(fn, items, cfg: ExecutorConfig, take, client=None) -> list:
    from distributed import as_completed

    own = client is None
    client = client or dask_client(cfg)
    try:
        futures = client.map(fn, items, retries=cfg.retries, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        failures = []
        for f in as_completed(futures):
            i = index[f.key]
            if f.status == "finished":
                take(i, f.result(), True)
            else:
                exc = f.exception()
                failures.append((i, f"{type(exc).__name__}: {exc}"))
                take(i, None, False)
            f.release()  # a streamed result is not kept on the cluster either
        return failures
    finally:
        if own:
            disconnect(client)


def run_shards(fn, items, cfg: ExecutorConfig = ExecutorConfig(), desc: str | None = None, progress: bool = True,
               unit: str = "shard", client=None, on_result=None, done: int = 0) -> list | None:
    """``[fn(x) for x in items]`` on ``cfg``'s executor, in input order, with a progress bar over
    completed items; :class:`ShardError` if any item failed after its retries. ``client``: an
    open ``distributed.Client`` to reuse (kind "dask").

    ``on_result(i, result)``, if given, is called in this process as each item finishes (in
    completion order), and the results are not kept: a long run streams them to disk and holds
    none in memory; ``run_shards`` then returns None. ``done``: items finished by an earlier run,
    shown as already complete on the bar."""
    items = list(items)
    results = None if on_result else [None] * len(items)
    b = progress_bar(total=len(items) + done, initial=done, desc=desc, progress=progress, unit=unit)

    def take(i, r, ok):
        if ok:
            if on_result:
                on_result(i, r)
            else:
                results[i] = r
        b.update(1)

    try:
        if cfg.kind == "dask":
            failures = _dask(fn, items, cfg, take, client)
        else:
            failures = _local(fn, items, cfg, take)
    finally:
        b.close()
    if failures:
        raise ShardError(sorted(failures))
    return results


def slurm_cluster(jobs: int, cores: int, memory: str, walltime: str, queue: str = "", account: str = "",
                  venv: str = "", log_dir: str = "logs/dask", dashboard: str = ":8787"):
    """A ``dask_jobqueue.SLURMCluster`` of ``jobs`` SLURM jobs, each ``cores`` single-threaded worker
    processes (one episode uses one core; MuJoCo is single-threaded) sharing ``memory``, for
    ``walltime`` (``HH:MM:SS``). Each job renders headless (``MUJOCO_GL=egl``) and activates
    ``venv`` (the project's ``.venv`` on the cluster's shared file system). The jobs are submitted
    (``sbatch``) by ``cluster.scale(jobs=...)``; the caller does that, keeps the cluster alive and
    gives its ``scheduler_address`` to the pipeline (params ``executor.address``)."""
    from dask_jobqueue import SLURMCluster

    for k, v in (("jobs", jobs), ("cores", cores)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ValueError(f"SLURM {k} must be a positive integer, got {v!r}")
    parts = walltime.split(":")
    if len(parts) != 3 or not all(p.isdigit() for p in parts):
        raise ValueError(f"SLURM walltime must be HH:MM:SS, got {walltime!r}")
    # headless rendering; no statistical profiler (a tenth of the throughput, see dask_client)
    prologue = ["export MUJOCO_GL=egl", "export DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False"] + \
        ([f"source {venv}/bin/activate"] if venv else [])
    return SLURMCluster(cores=cores, processes=cores, memory=memory, walltime=walltime, queue=queue or None,
                        account=account or None, job_script_prologue=prologue, log_directory=log_dir,
                        scheduler_options={"dashboard_address": dashboard})


def main(argv=None) -> int:
    """``python -m dyngrasp.infra.executors slurm ...``: start a SLURM cluster, print its address, keep it
    up until interrupted (``--dry-run``: print the job script and exit)."""
    import argparse
    import time

    ap = argparse.ArgumentParser(prog="python -m dyngrasp.infra.executors", description=main.__doc__)
    sub = ap.add_subparsers(dest="cmd", required=True)
    sl = sub.add_parser("slurm", help="Dask workers as SLURM jobs (dask-jobqueue)")
    sl.add_argument("--jobs", type=int, required=True, help="SLURM jobs (nodes) to submit")
    sl.add_argument("--cores", type=int, required=True, help="worker processes per job (= cores per task)")
    sl.add_argument("--memory", required=True, help="memory per job, e.g. 32GB")
    sl.add_argument("--walltime", required=True, help="per job, HH:MM:SS")
    sl.add_argument("--queue", default="", help="SLURM partition")
    sl.add_argument("--account", default="")
    sl.add_argument("--venv", default=os.path.dirname(os.path.dirname(os.path.abspath(sys.executable))),
                    help="virtual environment the jobs activate (default: this one)")
    sl.add_argument("--dry-run", action="store_true", help="print the job script and exit")
    args = ap.parse_args(argv)
    try:
        cluster = slurm_cluster(args.jobs, args.cores, args.memory, args.walltime, args.queue, args.account,
                                args.venv)
    except ValueError as exc:
        ap.error(str(exc))
    try:
        if args.dry_run:
            print(cluster.job_script())
            return 0
        cluster.scale(jobs=args.jobs)
        print(f"scheduler {cluster.scheduler_address} (put it in params.yaml executor.address); "
              f"dashboard {cluster.dashboard_link}; Ctrl-C stops the cluster", flush=True)
        while True:
            time.sleep(60)
    except KeyboardInterrupt:
        return 0
    finally:
        cluster.close()


if __name__ == "__main__":
    raise SystemExit(main())
