"""Progress bars: a live bar in a terminal, one summary line in a notebook report or a log.

:func:`bar` is the one place the library makes progress bars. When standard error is a
terminal it is a ``tqdm`` bar; elsewhere (a papermill-executed notebook, a redirected log) a
live bar would write hundreds of partial lines, so it counts silently and prints a single line
when the loop ends: ``<desc>: <n> <unit> in <t> s (<rate> per second)``.
"""
from __future__ import annotations

import sys
import time

from tqdm import tqdm


def live() -> bool:
    """True when standard error is an interactive terminal."""
    isatty = getattr(sys.stderr, "isatty", None)
    return bool(isatty and isatty())


class SummaryBar:
    """The part of tqdm's interface the library uses, printing one line when closed."""

    def __init__(self, iterable=None, total=None, initial: int = 0, desc: str | None = None,
                 unit: str = "it", **_):
        self.iterable, self.total, self.initial, self.n = iterable, total, int(initial), int(initial)
        self.desc, self.unit, self.postfix, self.closed = desc or "progress", unit, "", False
        self.t0 = time.perf_counter()

    def __iter__(self):
        try:
            for x in self.iterable:
                yield x
                self.n += 1
        finally:
            self.close()

    def update(self, k: int = 1) -> None:
        self.n += int(k)

    def set_postfix(self, **kw) -> None:
        self.postfix = ", ".join(f"{k} {v}" for k, v in kw.items())

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        dt = time.perf_counter() - self.t0
        done = self.n - self.initial
        line = f"{self.desc}: {done} {self.unit} in {dt:.1f} s"
        if done and dt > 0:  # the rate a person reads: items per second, or seconds per item when slow
            line += f" ({done / dt:,.1f} per second)" if done >= dt else f" ({dt / done:,.1f} s per {self.unit.rstrip('s') or 'item'})"
        if self.initial:
            line += f", {self.initial} done before"
        if self.postfix:
            line += f"; last: {self.postfix}"
        print(line, flush=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def bar(iterable=None, *, progress: bool = True, **kw):
    """A progress bar over ``iterable`` (or a manual one with ``total``); tqdm's keywords."""
    if not progress:
        return tqdm(iterable, disable=True, **kw)
    if live():
        return tqdm(iterable, **kw)
    return SummaryBar(iterable, **kw)
