"""Random streams: every draw comes from a ``numpy.random.Generator`` seeded by the set's seed and the
sample's index, so sample ``i`` is the same however many samples are drawn, in whatever order or on
however many workers.

A stream is named by its key, the integers after the seed: :func:`stream` ``(seed, *key)`` is
``numpy.random.default_rng([seed, *key])``. A key is the item's indices (test set, object,
trial, ...) and then, where one item draws from several streams, a tag below naming what the
stream draws. The tags are part of every result's seed: never renumber one.
"""
from __future__ import annotations

import operator

import numpy as np

# --- trials of the evaluation and the studies built on it (key: [set,] object, trial); the
# placement is drawn from the trial's key alone
PUSH = 1  # the executed grasp's own draws (its pushes): the episode's rng
PLAN = 2  # a planner's draws; followed by the method's index (the same for every run of a method)
CANDIDATES = 3  # the candidates of the candidate study and the lever ablation

# --- objects of a generated set (key: object i); grasp j of it draws from key (i, grasp_key(j))
POLICY = 0  # on-policy rounds: the planner's candidates of the object (no grasp has key 0)
EXPLORE = 1  # after POLICY: which of the other candidates are explored

# --- the label-agreement study (hand stage; key: item i)
AGREEMENT_ACTION = 1  # the action
AGREEMENT_PUSH = 2  # the pushes, the same for the fast and the slow settings

# --- the digital twin's robustness trials (key: object k, placement t)
TWIN_PLACEMENT = 0  # where the object is placed
TWIN_CALIBRATION = 1  # the error of the believed calibration
TWIN_RIG = 3  # the rig's perturbations
TWIN_PLAN = 4  # the planner's draws
TWIN_PUSH = 5  # the executed grasp's pushes


def stream(seed: int, *key: int) -> np.random.Generator:
    """The generator of stream ``key`` of a run seeded with ``seed``: ``default_rng([seed, *key])``
    (integers only, as numpy takes them)."""
    return np.random.default_rng([operator.index(seed), *(operator.index(k) for k in key)])


def grasp_key(j: int) -> int:
    """The key element of grasp ``j`` of an object: ``j + 1`` (0 is the object's :data:`POLICY`)."""
    return j + 1


def sample_rng(seed: int, i: int) -> np.random.Generator:
    """The generator of sample ``i`` of a set seeded with ``seed`` (independent of other samples)."""
    return stream(int(seed), int(i))
