"""A process pool that keeps results in input order (spawned workers: safe with EGL)."""
from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

from dyngrasp.infra.progress import bar


def _init():
    os.environ.setdefault("MUJOCO_GL", "egl")


def pool(n_workers: int) -> ProcessPoolExecutor:
    """A pool of ``n_workers`` spawned processes (fork would share an EGL context), each
    rendering headless."""
    return ProcessPoolExecutor(max_workers=n_workers, mp_context=get_context("spawn"), initializer=_init)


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
