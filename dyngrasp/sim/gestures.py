"""The gesture table: the paper's Table 1, as data.

Hand control is reduced to three gestures, each with one generalised degree of
freedom ``q`` in [0, 1]. For every gesture the table gives the target of the
six actuated hand coordinates as a function of ``q`` (radians):

* ``index``, ``middle``, ``ring``, ``little``, ``thumb_fe``: the *finger flexion
  angle* of a tendon-driven digit. The model has no single joint for it: each
  digit has three hinge joints driven by one fixed tendon, and the finger
  flexion angle is the tendon coordinate divided by the sum of its pulley radii,
  ``theta = sum_i r_i q_i / sum_i r_i``, i.e. the pulley-weighted mean of the
  digit's three joint angles (it equals each joint angle when they are equal).
  See ``assets/hand/README.md``.
* ``thumb_aa``: the thumb ab/adduction joint angle (a direct-drive motor).

Each cell of Table 1 is ``slope * q + offset``; the table below stores
``(slope, offset)`` so that it can be checked cell by cell against the paper.
"""
from __future__ import annotations

from types import MappingProxyType

GESTURES: tuple[str, ...] = ("medium_wrap", "power", "precision")
"""Gesture names, in the class order used by the networks."""

COORDINATES: tuple[str, ...] = ("index", "middle", "ring", "little", "thumb_aa", "thumb_fe")
"""Actuated hand coordinates, in the column order of Table 1."""

# (slope, offset) per cell: target = slope * q + offset  [rad]
_TABLE1 = {
    "medium_wrap": {"index": (1.57, 0.0), "middle": (1.57, 0.0), "ring": (1.57, 0.0),
                    "little": (1.57, 0.0), "thumb_aa": (0.0, 1.8), "thumb_fe": (0.3, 0.0)},
    "power": {"index": (1.57, 0.0), "middle": (1.4, 0.0), "ring": (1.4, 0.0),
              "little": (1.57, 0.0), "thumb_aa": (0.0, 1.4), "thumb_fe": (0.4, 0.0)},
    "precision": {"index": (1.57, 0.0), "middle": (1.57, 0.0), "ring": (0.0, 0.0),
                  "little": (0.0, 0.0), "thumb_aa": (0.0, 1.4), "thumb_fe": (0.2, 0.0)},
}
TABLE1 = MappingProxyType({g: MappingProxyType(dict(c)) for g, c in _TABLE1.items()})
"""Read-only view of Table 1: ``TABLE1[gesture][coordinate] == (slope, offset)``."""


def check_gesture(gesture: str) -> str:
    """Return ``gesture`` if it is a known gesture name, else raise ``ValueError``."""
    if gesture not in TABLE1:
        raise ValueError(f"unknown gesture {gesture!r}; expected one of {', '.join(GESTURES)}")
    return gesture


def joint_targets(gesture: str, q: float) -> dict[str, float]:
    """Targets of the six actuated coordinates for ``gesture`` at ``q`` (radians).

    ``q`` must lie in [0, 1]. Returns a dict with keys
    ``index, middle, ring, little, thumb_aa, thumb_fe``.
    """
    check_gesture(gesture)
    q = float(q)
    if not 0.0 <= q <= 1.0:  # also rejects NaN
        raise ValueError(f"gesture DoF q must be in [0, 1], got {q}")
    return {c: slope * q + offset for c, (slope, offset) in TABLE1[gesture].items()}


ROD_ASPECT = 2.0  # longest extent at least this many times the middle one


ROD_SECTION_ASPECT = 1.5  # and a compact cross-section: middle at most 1.5x the smallest


POWER_MIN_LONGEST = 0.04  # the paper's 4 cm


def gesture_label(extents) -> str:
    """The paper's labelling rule for the gesture dataset.

    With the object's extents sorted ``e1 >= e2 >= e3`` (m): it is **rod-shaped** when it is
    elongated, ``e1 >= 2 e2``, with a compact cross-section, ``e2 <= 1.5 e3`` (a rod, not a
    plank or a card), and gets the **medium wrap**; otherwise **power** when the longest side
    ``e1`` exceeds 4 cm, else **precision**.
    """
    e1, e2, e3 = sorted((float(e) for e in extents), reverse=True)
    if e1 >= ROD_ASPECT * e2 and e2 <= ROD_SECTION_ASPECT * e3:
        return "medium_wrap"
    return "power" if e1 > POWER_MIN_LONGEST else "precision"
