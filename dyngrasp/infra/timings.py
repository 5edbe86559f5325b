"""Wall times: kept in ``timings/*.json``, apart from the result metrics in ``metrics/*.json``.

A wall time depends on the machine and its load, so a re-run with the same parameters changes
it; the result metrics do not change. Every timing file names the CPU it was measured on and, when
measured here, the machine, library builds, threads and commit (:mod:`dyngrasp.infra.provenance`).
"""
from __future__ import annotations

import json
from pathlib import Path

from dyngrasp.infra.metrics import write_metrics
from dyngrasp.infra.provenance import cpu_line, machine, provenance


def cpu_name() -> str:
    """The CPU model and the cores this process may use, e.g. ``"AMD EPYC 7B13, 2 cores"``."""
    return cpu_line(machine())


def write_timings(path: str | Path, timings: dict, cpu: str | None = None) -> Path:
    """Write a timing file (JSON, sorted keys), adding the CPU it was measured on: this machine's, with
    its full :func:`~dyngrasp.infra.provenance.provenance`, or ``cpu`` for times measured elsewhere
    (e.g. read from the executed notebooks of a run; no provenance of this machine is added then)."""
    extra = {"cpu": cpu} if cpu else {"cpu": cpu_name(), "provenance": provenance()}
    return write_metrics(path, {**timings, **extra}, digits=4)


def read(path: str | Path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"timing file {path} not found (run its stage: dvc repro)")
    return json.loads(path.read_text())
