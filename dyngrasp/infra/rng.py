"""Random streams: every draw comes from a ``numpy.random.Generator`` seeded by the set's seed and the
sample's index, so sample ``i`` is the same however many samples are drawn, in whatever order or on
however many workers."""
from __future__ import annotations

import numpy as np


def sample_rng(seed: int, i: int) -> np.random.Generator:
    """The generator of sample ``i`` of a set seeded with ``seed`` (independent of other samples)."""
    return np.random.default_rng([int(seed), int(i)])
