"""Checked values: numbers, counts and ranges, with errors that name the offending key."""
from __future__ import annotations

import math


class ParamsError(ValueError):
    """A bad value in params.yaml (or in parameters passed to a notebook)."""


def check_number(value, key: str, lo=None, hi=None, integer=False, src="params") -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParamsError(f"{src}: {key} must be a number, got {value!r}")
    if integer and int(value) != value:
        raise ParamsError(f"{src}: {key} must be an integer, got {value!r}")
    if not math.isfinite(value):
        raise ParamsError(f"{src}: {key} must be finite, got {value!r}")
    if lo is not None and value < lo:
        raise ParamsError(f"{src}: {key} = {value} must be >= {lo}")
    if hi is not None and value > hi:
        raise ParamsError(f"{src}: {key} = {value} must be <= {hi}")
    return value


def check_count(value, key: str, minimum: int = 1, src: str = "params") -> int:
    """A non-negative integer count (e.g. number of samples) >= ``minimum``."""
    return int(check_number(value, key, lo=minimum, integer=True, src=src))


def check_range(value, key: str, lo=None, hi=None, src: str = "params") -> tuple[float, float]:
    """A ``[low, high]`` pair with ``low <= high`` (inverted ranges are an error)."""
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ParamsError(f"{src}: {key} must be a [low, high] pair, got {value!r}")
    a = check_number(value[0], f"{key}[0]", lo, hi, src=src)
    b = check_number(value[1], f"{key}[1]", lo, hi, src=src)
    if a > b:
        raise ParamsError(f"{src}: {key} = [{a}, {b}] is inverted (low > high)")
    return float(a), float(b)


def config_range(name: str, r, lo=None, hi=None) -> tuple[float, float]:
    """A configuration object's ``[low, high]`` range (``check_range`` with the object as source)."""
    return check_range(r, name, lo, hi, src="config")
