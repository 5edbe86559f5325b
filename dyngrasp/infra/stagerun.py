"""Run one pipeline stage's command and record what it cost: wall time and peak memory.

    python -m dyngrasp.infra.stagerun NAME -- COMMAND [ARGS...]

Every ``dvc.yaml`` stage runs its command through this wrapper. When the command succeeds, it
writes ``timings/stages/NAME.json``: the wall time, the peak resident memory of the stage's
whole process tree (the command, its kernel and its worker processes, summed; sampled every
:data:`SAMPLE_S` seconds from ``/proc``), the peak of its largest single process (the kernel's
``ru_maxrss``, exact), the worker-free CPU time, when it was computed and on which CPU. The file
is a stage output, so a stage that DVC restores from its run cache brings back the record of
the run that computed it, with that run's date: a time is the time of a computation, never of
a cache hit. A failing command writes nothing and passes its exit status on.
"""
from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import threading
import time
from datetime import datetime, timezone
from pathlib import Path

from dyngrasp.infra.timings import write_timings

SAMPLE_S = 0.5  # seconds between memory samples
STAGES_DIR = Path("timings") / "stages"


def _children_map() -> dict[int, list[int]]:
    """Parent pid -> child pids of every process this user can see (from ``/proc/*/stat``)."""
    out: dict[int, list[int]] = {}
    for entry in os.scandir("/proc"):
        if not entry.name.isdigit():
            continue
        try:
            stat = Path(entry.path, "stat").read_text()
        except OSError:
            continue
        # pid (comm) state ppid ...; comm may hold spaces and parentheses: split after the last ')'
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        out.setdefault(ppid, []).append(int(entry.name))
    return out


def tree_rss_bytes(pid: int) -> int:
    """Resident memory [bytes] of process ``pid`` and all its descendants, summed (0 where
    ``/proc`` cannot be read)."""
    page = os.sysconf("SC_PAGE_SIZE")
    kids = _children_map()
    total, todo, seen = 0, [pid], set()
    while todo:
        p = todo.pop()
        if p in seen:
            continue
        seen.add(p)
        try:
            total += int(Path(f"/proc/{p}/statm").read_text().split()[1]) * page
        except (OSError, IndexError, ValueError):
            pass
        todo.extend(kids.get(p, []))
    return total


class _Sampler(threading.Thread):
    """Samples the process tree's resident memory until stopped; keeps the peak."""

    def __init__(self, pid: int, every: float = SAMPLE_S):
        super().__init__(daemon=True)
        self.pid, self.every, self.peak = pid, every, 0
        self._done = threading.Event()

    def run(self):
        while not self._done.is_set():
            self.peak = max(self.peak, tree_rss_bytes(self.pid))
            self._done.wait(self.every)

    def stop(self):
        self._done.set()
        self.join()


def run_stage(name: str, command: list[str], out_dir: Path = STAGES_DIR) -> int:
    """Run ``command``; on success write ``out_dir/NAME.json`` (see the module doc). Returns the
    command's exit status."""
    if not name or "/" in name or name.startswith("."):
        raise ValueError(f"a stage name must be a plain file name, got {name!r}")
    if not command:
        raise ValueError("no command to run (python -m dyngrasp.infra.stagerun NAME -- COMMAND ...)")
    computed_at = datetime.now(timezone.utc).replace(microsecond=0).isoformat()
    t0 = time.perf_counter()
    proc = subprocess.Popen(command)
    sampler = _Sampler(proc.pid)
    sampler.start()
    try:
        rc = proc.wait()
    except KeyboardInterrupt:
        proc.terminate()
        proc.wait()
        raise
    finally:
        sampler.stop()
    wall = time.perf_counter() - t0
    if rc != 0:
        return rc
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)  # the stage's processes, all waited for
    write_timings(Path(out_dir) / f"{name}.json", {
        "stage": name, "wall_s": wall, "computed_at": computed_at,
        "peak_rss_bytes": sampler.peak,  # the whole tree, summed, sampled
        "largest_process_rss_bytes": int(usage.ru_maxrss) * 1024,  # Linux reports KiB
        "cpu_s": usage.ru_utime + usage.ru_stime, "sample_s": SAMPLE_S,
    })
    return rc


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--" not in argv:
        argv_help = ["-h"] if not argv else argv
        ap = argparse.ArgumentParser(prog="python -m dyngrasp.infra.stagerun", description=__doc__.split("\n")[0])
        ap.add_argument("name")
        ap.parse_args(argv_help)
        ap.error("give the command after --: python -m dyngrasp.infra.stagerun NAME -- COMMAND ...")
    i = argv.index("--")
    head, command = argv[:i], argv[i + 1:]
    ap = argparse.ArgumentParser(prog="python -m dyngrasp.infra.stagerun", description=__doc__.split("\n")[0])
    ap.add_argument("name", help="the stage's name (its record: timings/stages/NAME.json)")
    ap.add_argument("--out-dir", type=Path, default=STAGES_DIR)
    args = ap.parse_args(head)
    if not command:
        ap.error("no command after --")
    return run_stage(args.name, command, args.out_dir)


if __name__ == "__main__":
    raise SystemExit(main())
