import math

import pytest

from dyngrasp.sim import gestures

# The paper's Table 1, cell by cell, as printed (q x slope, or a constant).
PAPER_TABLE1 = {
    "medium_wrap": ["q*1.57", "q*1.57", "q*1.57", "q*1.57", "1.8", "q*0.3"],
    "power": ["q*1.57", "q*1.4", "q*1.4", "q*1.57", "1.4", "q*0.4"],
    "precision": ["q*1.57", "q*1.57", "0", "0", "1.4", "q*0.2"],
}


def _cell(text: str, q: float) -> float:
    return q * float(text[2:]) if text.startswith("q*") else float(text)


def test_names_and_columns():
    assert gestures.GESTURES == ("medium_wrap", "power", "precision")
    assert gestures.COORDINATES == ("index", "middle", "ring", "little", "thumb_aa", "thumb_fe")


@pytest.mark.parametrize("gesture", list(PAPER_TABLE1))
@pytest.mark.parametrize("q", [0.0, 0.25, 0.5, 0.8, 1.0])
def test_table1_cell_by_cell(gesture, q):
    targets = gestures.joint_targets(gesture, q)
    assert list(targets) == list(gestures.COORDINATES)
    for coord, cell in zip(gestures.COORDINATES, PAPER_TABLE1[gesture]):
        assert targets[coord] == pytest.approx(_cell(cell, q), abs=1e-12), (gesture, coord, q)


def test_table_is_read_only():
    with pytest.raises(TypeError):
        gestures.TABLE1["power"]["index"] = (0.0, 0.0)


@pytest.mark.parametrize("q", [-0.01, 1.01, math.nan, math.inf])
def test_bad_q(q):
    with pytest.raises(ValueError, match="q must be in"):
        gestures.joint_targets("power", q)


def test_unknown_gesture():
    with pytest.raises(ValueError, match="unknown gesture 'pinch'"):
        gestures.joint_targets("pinch", 0.5)
