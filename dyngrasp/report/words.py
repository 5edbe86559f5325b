"""Identifiers as figures and reports say them: episode phases in words, other names (gestures,
objects, method keys) with spaces for underscores. One small module, so that a stage whose figure
titles use it does not depend on the plotting code."""
from __future__ import annotations

PHASE_WORDS = {"approach": "approach", "settle": "settled", "close_fingers": "fingers closed",
               "close_thumb": "thumb closed", "hold": "closed on the table", "lift": "lifting",
               "hold_lifted": "held after the lift", "push": "pushed", "rest": "after a push"}
"""The episode's phases (``dyngrasp.sim.episode.schedule.PHASE_NAMES``) as a figure's titles say them."""


def readable(name: str) -> str:
    """``name`` as a figure's text says it: an episode phase in words (:data:`PHASE_WORDS`), any
    other identifier with spaces for underscores."""
    return PHASE_WORDS.get(name, str(name).replace("_", " "))
