"""A process pool that keeps results in input order (spawned workers: safe with EGL)."""
from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from multiprocessing import get_context

from dyngrasp.infra.progress import bar


def _init():
    os.environ.setdefault("MUJOCO_GL", "egl")


# A worker is one of as many processes as there are cores: a BLAS or OpenMP library that starts a
# thread per core in every worker oversubscribes the cores (OpenBLAS's idle threads spin), which
# made a two-worker run no faster than one process. Workers therefore get one thread each,
# as Dask's nanny sets for its workers. Results do not depend on it (tests/test_parallel.py).
WORKER_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


@contextmanager
def single_threaded_children():
    """Processes started inside this block get one BLAS/OpenMP/torch thread (the variables are
    read when a library loads, so they are set in the parent before spawning, then restored)."""
    saved = {k: os.environ.get(k) for k in WORKER_THREAD_VARS}
    os.environ.update({k: "1" for k in WORKER_THREAD_VARS})
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


@contextmanager
def pool(n_workers: int):
    """A pool of ``n_workers`` spawned processes (fork would share an EGL context), each
    rendering headless with one BLAS/OpenMP thread (use it as ``with pool(n) as ex:``; workers
    are spawned as work is submitted, inside the block)."""
    with single_threaded_children(), ProcessPoolExecutor(max_workers=n_workers, mp_context=get_context("spawn"),
                                                         initializer=_init) as ex:
        yield ex


def pmap(fn, items, n_workers: int = 0, desc: str | None = None, progress: bool = True, chunksize: int = 1,
         unit: str = "it"):
    """``[fn(x) for x in items]``, on ``n_workers`` processes when more than one, with a
    progress bar counting ``unit`` (its rate shown).

    ``fn`` must be a module-level function (it is pickled to the workers).
    """
    items = list(items)
    if n_workers <= 1 or len(items) <= 1:
        return [fn(x) for x in bar(items, desc=desc, progress=progress, unit=unit)]
    with pool(min(n_workers, len(items))) as ex:
        return list(bar(ex.map(fn, items, chunksize=chunksize), total=len(items), desc=desc,
                         progress=progress, unit=unit))
