"""Q1 comparison: the inclined-face threshold, the Q1 metrics over evaluation trials."""
import math

import numpy as np
import pandas as pd
import pytest

from dyngrasp.studies import comparison
from dyngrasp.sim import quality


def test_inclined_faces_are_force_closure_only_above_tan30():
    mus = [0.3, 0.5, 0.57, 0.58, 0.7, 1.0]
    df = comparison.inclined_face_q1(mus)
    for mu, q in zip(df["mu"], df["q1"]):
        assert (q > 0) == (mu > comparison.TAN30), (mu, q)
    assert np.all(np.diff(df["q1"]) >= 0)


def test_inclined_face_contacts_lie_on_the_faces():
    side, length = 0.05, 0.10
    p, n, c = comparison.inclined_face_contacts(side, length)
    h = side * math.sqrt(3) / 2
    for pt, nr in zip(p, n):
        assert nr[2] < 0 and abs(np.degrees(np.arcsin(-nr[2])) - 30.0) < 1e-9  # 30 deg below horizontal
        # the point is on the line from the base corner to the apex
        sx = np.sign(pt[0])
        assert abs(pt[2] - h * (1 - abs(pt[0]) / (side / 2))) < 1e-12 and sx != 0
    # adding a contact from below on the resting face makes the grasp force-closure at low mu
    p2 = np.vstack([p, [[0.0, 0.0, 0.0]]])
    n2 = np.vstack([n, [[0.0, 0.0, 1.0]]])
    assert quality.q1(p, n, 0.4, c) == 0.0
    assert quality.q1(p2, n2, 0.4, c) > 0.0


def test_q1_metrics_over_trials():
    rows = []
    for s, q_ours, q_static in (("ycb", 0.2, 0.1), ("thin", 0.0, 0.0), ("ycb", 0.4, 0.3)):
        rows.append({"method": "ours", "test_set": s, "q1_after_lift": q_ours, "success": q_ours > 0,
                     "n_contacts_after_lift": 3, "resting_face_contacts": 0.5})
        rows.append({"method": "static", "test_set": s, "q1_after_lift": 0.0, "success": False,
                     "static_q1": q_static, "static_force_closure": q_static > 0})
    m = comparison.q1_metrics(pd.DataFrame(rows))
    assert m["q1_ours_mean"] == pytest.approx(0.2)
    assert m["q1_static_mean"] == pytest.approx(0.4 / 3)
    assert m["static_force_closure_rate"] == pytest.approx(2 / 3)
    assert m["thin_q1_ours_mean"] == 0.0 and m["thin_q1_static_mean"] == 0.0
    assert m["ycb_q1_ours_mean"] == pytest.approx(0.3)
    assert m["q1_ours_mean_successful"] == pytest.approx(0.3)
