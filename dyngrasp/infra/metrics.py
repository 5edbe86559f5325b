"""Writing metric files: JSON, sorted keys, floats rounded so that re-runs diff cleanly."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from dyngrasp.infra.io import atomic_write_text


def clean(x, digits: int | None = None):
    """A JSON-ready copy of ``x``: numpy scalars and arrays as Python values, non-finite floats
    as None, floats rounded to ``digits`` (None: not rounded)."""
    if isinstance(x, dict):
        return {str(k): clean(v, digits) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [clean(v, digits) for v in x]
    if isinstance(x, np.ndarray):
        return clean(x.tolist(), digits)
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        x = float(x)
        if not math.isfinite(x):
            return None
        return x if digits is None else round(x, digits)
    return x


def write_metrics(path: str | Path, metrics: dict, digits: int = 6) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return atomic_write_text(path, json.dumps(clean(metrics, digits), indent=2, sort_keys=True) + "\n")


def wilson_interval(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """95% Wilson score interval of a binomial proportion (``(nan, nan)`` for n = 0)."""
    if n == 0:
        return (math.nan, math.nan)
    p = successes / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, centre - half), min(1.0, centre + half))


def paired_change(before, after, key=("object_index", "placement"), outcome: str = "held") -> dict:
    """The same trials (matched on ``key``) under two conditions: ``lost`` (``outcome`` true
    before, false after), ``gained`` (the reverse) and ``p_paired``, the two-sided exact sign test
    of lost against gained (1 when no trial changed). ``before`` and ``after`` are DataFrames."""
    from scipy.stats import binomtest

    key = list(key)
    m = before[key + [outcome]].merge(after[key + [outcome]], on=key, suffixes=("_before", "_after"))
    a, b = m[f"{outcome}_before"].astype(bool), m[f"{outcome}_after"].astype(bool)
    lost, gained = int((a & ~b).sum()), int((~a & b).sum())
    p = float(binomtest(lost, lost + gained).pvalue) if lost + gained else 1.0
    return {"lost": lost, "gained": gained, "p_paired": p}
