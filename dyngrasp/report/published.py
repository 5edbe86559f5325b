"""The paper's published numbers, read from ``published.yaml`` beside this module.

One home: notebooks, Table 3, ``RESULTS.md`` and the README summary all compare against
:func:`value` / :func:`table3_rows`, never against numbers typed where they are used.
"""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import yaml

PUBLISHED_FILE = Path(__file__).with_name("published.yaml")


@lru_cache(maxsize=1)
def load() -> dict:
    """The whole file: ``claims`` (name -> value, where, text) and ``table3`` (published rows)."""
    data = yaml.safe_load(PUBLISHED_FILE.read_text())
    if not isinstance(data, dict) or "claims" not in data or "table3" not in data:
        raise ValueError(f"{PUBLISHED_FILE}: expected the sections 'claims' and 'table3'")
    return data


def claim(name: str) -> dict:
    """One published claim: ``{"value": ..., "where": ..., "text": ...}``."""
    claims = load()["claims"]
    if name not in claims:
        raise KeyError(f"no published claim {name!r} in {PUBLISHED_FILE.name} (known: {', '.join(sorted(claims))})")
    return claims[name]


def value(name: str):
    """The published value of ``name`` (None where the paper states no number)."""
    return claim(name)["value"]


def table3_rows() -> list[dict]:
    """Table 3's published rows, each marked as published (not re-run)."""
    return [{**r, "method": f"{r['method']}, published"} for r in load()["table3"]]


def success_rates() -> dict[str, float]:
    """The paper's success rate per test set (unseen, ycb, thin)."""
    return {s: float(value(f"{s}_success_rate")) for s in ("unseen", "ycb", "thin")}
