"""Platt scaling of the DGQNN's score (dyngrasp.learn.calibration)."""
import numpy as np
import pytest

from dyngrasp.learn import calibration


def _overconfident(n=4000, seed=0):
    """Scores that rank well but claim far more success than occurs (as the balanced loss does)."""
    rng = np.random.default_rng(seed)
    true_p = rng.uniform(0.0, 0.4, n)
    y = rng.uniform(size=n) < true_p
    score = np.clip(true_p * 2.2 + rng.normal(0, 0.02, n), 0, 1)
    return score, y


def test_platt_recovers_a_known_logistic_map():
    rng = np.random.default_rng(1)
    s = rng.uniform(-1, 1, 20_000)
    y = rng.uniform(size=s.size) < 1 / (1 + np.exp(-(3.0 * s - 1.0)))
    p = calibration.Platt.fit(s, y)
    assert p.a == pytest.approx(3.0, abs=0.15) and p.b == pytest.approx(-1.0, abs=0.08)
    assert p.n_fit == s.size


def test_platt_keeps_the_ranking_and_lowers_the_calibration_error():
    s, y = _overconfident()
    p = calibration.Platt.fit(s[:2000], y[:2000])
    cal = p(s[2000:])
    assert p.a > 0
    order_raw, order_cal = np.argsort(s[2000:], kind="stable"), np.argsort(cal, kind="stable")
    assert (order_raw == order_cal).all()  # the same ranking: the planner's first choice cannot change
    assert int(np.argmax(cal)) == int(np.argmax(s[2000:]))
    raw_ece = calibration.expected_calibration_error(s[2000:], y[2000:])
    cal_ece = calibration.expected_calibration_error(cal, y[2000:])
    assert raw_ece > 0.1 and cal_ece < raw_ece / 3


def test_summary_reports_both_sides():
    s, y = _overconfident(seed=2)
    p = calibration.Platt.fit(s[:2000], y[:2000])
    out = calibration.summary(p, s[2000:], y[2000:], "val")
    assert out["method"] == "platt" and out["fit_split"] == "val" and out["n_test"] == 2000
    assert out["test_ece_calibrated"] < out["test_ece_raw"]
    assert out["test_brier_calibrated"] < out["test_brier_raw"]
    assert out["test_majority_accuracy"] == pytest.approx(max(y[2000:].mean(), 1 - y[2000:].mean()), abs=1e-6)
    # the raw scores claim success above 0.5 where it occurs at most 40 % of the time
    assert out["test_accuracy_calibrated"] > out["test_accuracy_raw"] + 0.05


def test_ece_and_brier_of_perfect_and_wrong_predictions():
    y = np.array([0, 1, 0, 1], bool)
    assert calibration.expected_calibration_error(y.astype(float), y) == 0.0
    assert calibration.brier_score(y.astype(float), y) == 0.0
    assert calibration.brier_score(1 - y.astype(float), y) == 1.0
    assert calibration.expected_calibration_error(np.full(4, 0.5), y) == 0.0
    assert calibration.expected_calibration_error(np.full(4, 0.9), y) == pytest.approx(0.4)


@pytest.mark.parametrize("scores, labels, match", [
    ([0.1, np.nan], [True, False], "finite"),
    ([0.1, 0.2], [True], "labels"),
])
def test_platt_rejects_what_it_cannot_calibrate(scores, labels, match):
    with pytest.raises(ValueError, match=match):
        calibration.Platt.fit(scores, labels)


def test_scores_that_fall_with_success_get_the_constant_map():
    """The likelihood's maximum on a >= 0: the smoothed base rate, whatever the score."""
    p = calibration.Platt.fit([0.9, 0.8, 0.7, 0.2, 0.1], [False, False, False, True, True])
    assert p.a == 0.0 and p.to_dict()["constant"]
    # Platt's targets: 3/4 for the 2 successes, 1/5 for the 3 failures: mean 0.42
    assert p([0.0, 0.5, 1.0]) == pytest.approx([0.42] * 3)


def test_one_class_or_constant_scores_get_the_constant_map():
    """A validation split without successes (a smoke run's): Platt's target for its 3 failures is 1/5."""
    p = calibration.Platt.fit([0.1, 0.2, 0.3], [False, False, False])
    assert p.a == 0.0 and p([0.0, 1.0]) == pytest.approx([0.2, 0.2])
    q = calibration.Platt.fit([0.5, 0.5, 0.5, 0.5], [True, False, False, True])
    assert q.a == 0.0 and q([0.5]) == pytest.approx([0.5])


def test_empty_splits_give_the_prior_and_nan_scores():
    """A tiny run's empty split: Platt's prior (1/2) as the map, NaN for every test measure."""
    p = calibration.Platt.fit([], [])
    assert p.a == 0.0 and p.n_fit == 0 and p([0.3]) == pytest.approx([0.5])
    assert calibration.Platt.fit([0.4], [True])([0.0]) == pytest.approx([2 / 3])
    out = calibration.summary(p, [], [], "val")
    assert out["n_test"] == 0 and all(np.isnan(out[k]) for k in (
        "test_ece_raw", "test_ece_calibrated", "test_brier_raw", "test_accuracy_calibrated", "test_majority_accuracy"))


def test_ece_is_the_reliability_tables():
    """The ECE uses the reliability diagram's bins: a score on a bin edge falls where the table puts it."""
    from dyngrasp.learn import scores

    p = np.array([0.3, 0.6, 0.7, 0.05, 0.95, 0.3])
    y = np.array([1, 0, 1, 0, 1, 0], bool)
    t = scores.calibration(p, y)
    t = t[t["n"] > 0]
    want = float((t["n"] / len(p) * (t["observed"] - t["mean_predicted"]).abs()).sum())
    assert calibration.expected_calibration_error(p, y) == pytest.approx(want)
    assert calibration.expected_calibration_error(p, y) == pytest.approx((0.3 + 0.4 + 0.3 + 0.05 + 0.05 + 0.3) / 6)
