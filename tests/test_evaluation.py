"""Evaluation: Wilson intervals, deterministic trials, the same placements for all methods (the
command line: tests/test_cli.py)."""
import math
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
import torch

from dyngrasp import config
from dyngrasp.evaluate import evaluation
from dyngrasp.infra import metrics
from dyngrasp.report import results
from dyngrasp.learn import training
from dyngrasp.learn.nets import DGQNN, GSNN
from dyngrasp.evaluate.evaluation import EvalConfig
from dyngrasp.infra import checks
from dyngrasp.learn.checkpoints import save_checkpoint
from dyngrasp.learn import schedule


def test_wilson_interval_known_values():
    lo, hi = metrics.wilson_interval(5, 10)
    assert lo == pytest.approx(0.2366, abs=1e-4) and hi == pytest.approx(0.7634, abs=1e-4)
    lo, hi = metrics.wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-4)
    lo, hi = metrics.wilson_interval(20, 20)
    assert hi == 1.0 and lo == pytest.approx(0.8389, abs=1e-4)
    assert all(np.isnan(metrics.wilson_interval(0, 0)))


@pytest.fixture(scope="module")
def cfg(checkpoints):
    c = EvalConfig.from_params(config.load_params())
    gen = replace(c.gen, settle_s=0.2)
    return replace(c, trials=1, methods=("ours", "random", "centroid"), gen=gen,
                   gsnn_checkpoint=str(checkpoints / "gsnn.pt"), dgqnn_checkpoint=str(checkpoints / "dgqnn.pt"))


def _strip_times(rows):
    return [{k: v for k, v in r.items() if "time" not in k} for r in rows]


def test_a_trial_is_deterministic_and_methods_share_the_placement(cfg):
    src = evaluation.set_sources("unseen")[0]
    a = evaluation.run_trial((src, cfg, 0, 0, 0))
    b = evaluation.run_trial((src, cfg, 0, 0, 0))
    assert _strip_times(a) == _strip_times(b)
    assert [r["method"] for r in a] == list(cfg.methods)
    assert len({(r["x0"], r["y0"], r["yaw0"]) for r in a}) == 1
    other = evaluation.run_trial((src, cfg, 0, 0, 1))
    assert other[0]["x0"] != a[0]["x0"]
    for r in a:
        assert isinstance(r["success"], bool) and r["q1_after_lift"] >= 0.0


def test_summary_has_rates_intervals_and_per_object_results(cfg):
    srcs = {"thin": evaluation.set_sources("thin")[:2]}
    df, skipped = evaluation.evaluate(srcs, replace(cfg, methods=("centroid",)), progress=False)
    s = evaluation.summarize(df, skipped)
    m = s["methods"]["centroid"]
    assert m["thin"]["n_trials"] == 2 and len(m["per_object"]) == 2
    lo, hi = m["thin"]["ci95"]
    assert 0.0 <= lo <= m["thin_success_rate"] <= hi <= 1.0
    assert set(s["planning_time_s"]["centroid"]) >= {"median", "p95"}  # timings apart from the metrics
    assert "planning_time_s" not in m and "planning_time_s" not in evaluation.headline(s, "centroid")
    assert m["thin"]["q1_after_lift_mean"] >= 0.0
    t3 = results.table3(s["methods"], s["planning_time_s"], cpu="test CPU")
    assert "Liu et al. (2019)" in set(t3["method"])
    md = results.table3_markdown(t3)
    assert "| centroid heuristic | re-run here (test CPU) |" in md
    # the static planners' published Q1 with the planned ones, the paper's own with the executed ones
    assert "| Liu et al. (2019) | published (not re-run) | / | / | 0.23 | 3 s | 66.0 % |" in md
    assert "| paper (ours) | published (not re-run) | 0.31 | / | / | 0.41 s | 92.0 % |" in md
    # executed Q1 in the executed columns for every method, the static planner's planned Q1 apart
    row = t3.set_index("method").loc["centroid heuristic"]
    assert row.q1_all == m["q1_after_lift_mean"] and math.isnan(row.q1_planned_ycb)
    assert "Q1 planned" in " ".join(results.TABLE3_COLUMNS) and "Q1 executed" in results.TABLE3_COLUMNS[2]
    assert "3.0000" not in md


def test_size_bands_cover_every_length_once_and_the_summary_splits_each_set_by_them():
    """Each length falls into exactly one band (lower edges excluded above the first); the summary's
    ``by_size`` and per-set ``failures`` add up to the set's own trials and failures."""
    import pandas as pd

    assert evaluation.size_band(0.0) == evaluation.size_band(0.045) == "<= 4.5 cm"
    assert evaluation.size_band(0.0451) == evaluation.size_band(0.13) == "4.5-13 cm"
    assert evaluation.size_band(0.1301) == evaluation.size_band(2.0) == "> 13 cm"
    for bad in (-0.01, float("nan")):
        with pytest.raises(ValueError, match="longest extent"):
            evaluation.size_band(bad)
    df = pd.DataFrame({"method": ["ours"] * 5, "test_set": ["ycb"] * 4 + ["thin"],
                       "object": ["a", "b", "c", "d", "e"], "longest_m": [0.03, 0.08, 0.2, 0.2, 0.06],
                       "success": [True, False, True, False, False], "gesture": ["power"] * 5,
                       "label_gesture": ["power"] * 5, "q1_after_lift": [0.1, 0.0, 0.2, 0.0, 0.0],
                       "failure": ["", "not_lifted", "", "dropped_during_push", "not_lifted"], "plan_time_s": [0.01] * 5})
    ycb = evaluation.summarize(df)["methods"]["ours"]["ycb"]
    assert list(ycb["by_size"]) == ["<= 4.5 cm", "4.5-13 cm", "> 13 cm"]
    assert [r["n_trials"] for r in ycb["by_size"].values()] == [1, 1, 2]
    assert ycb["by_size"]["> 13 cm"]["success_rate"] == 0.5
    assert ycb["failures"] == {"not_lifted": 1, "dropped_during_push": 1}
    table = results.size_table(evaluation.summarize(df)["methods"])
    assert "| YCB test50 | > 13 cm | 50.0 % [" in table and "(n=2) |" in table
    assert "| thin | 4.5-13 cm | 0.0 % [" in table


def test_seconds_keep_measured_precision():
    assert results.seconds(3.0) == "3 s" and results.seconds(0.011463) == "0.011 s"
    assert results.seconds(0.41) == "0.41 s" and results.seconds(float("nan")) == "/"


def test_eval_params_are_validated():
    p = config.load_params()
    p["evaluate"]["methods"] = ["ours", "magic"]
    with pytest.raises(checks.ParamsError, match="evaluate.methods"):
        EvalConfig.from_params(p)  # the names: where the evaluation's vocabulary lives
    p = config.load_params()
    p["evaluate"]["trials"] = 0
    with pytest.raises(checks.ParamsError, match="evaluate.trials"):
        config.validate(p)
    p = config.load_params()
    p["q1"]["mu"] = [0.5]
    with pytest.raises(checks.ParamsError, match="q1.mu"):
        config.validate(p)


def test_candidate_study_executes_the_top_and_random_candidates(cfg):
    srcs = {"unseen": evaluation.set_sources("unseen")[:1]}
    df = evaluation.candidate_study(srcs, cfg, n_top=2, n_random=3, progress=False)
    assert sorted(df["pick"].value_counts().to_dict().items()) == [("random", 3), ("top", 2)]
    top = df[df["pick"] == "top"].sort_values("rank")
    assert top["score"].iloc[0] >= top["score"].iloc[1]  # rank 0 is the best score
    s = evaluation.study_summary(df)
    assert s["all"]["placements"] == 1
    assert 0.0 <= s["all"]["random_candidate_success"] <= 1.0
    again = evaluation.candidate_study(srcs, cfg, n_top=2, n_random=3, progress=False)
    assert df.equals(again)  # deterministic
    # the outcome-driven choice (the configured one): the top candidates are of the gesture whose best
    # candidate scores highest, the random ones drawn from C of every gesture
    assert cfg.gesture_choice == "outcome"
    assert top["gesture"].nunique() == 1 and top["score"].iloc[0] == df["score"].max()
    gsnn = replace(cfg, planner=replace(cfg.planner, gesture_choice="gsnn"))
    one = evaluation.candidate_study(srcs, gsnn, n_top=1, n_random=4, progress=False)
    assert one["gesture"].nunique() == 1  # the GSNN's gesture only


def test_gesture_rule_agreement_per_set():
    import pandas as pd

    df = pd.DataFrame({"method": ["ours"] * 4 + ["random"] * 2, "test_set": ["ycb", "ycb", "thin", "thin", "ycb", "thin"],
                       "object": list("abcdab"), "gesture": ["power", "precision", "power", None, "power", "power"],
                       "label_gesture": ["power", "power", "power", "power", "power", "power"],
                       "success": [True, False, True, False, True, False], "failure": ["", "dropped", "", "planning_failed",
                                                                                        "", "slipped"],
                       "plan_time_s": 0.01, "q1_after_lift": 0.0, "longest_m": 0.1})
    s = evaluation.summarize(df)
    # planning failures (no gesture) are left out of the agreement
    assert s["methods"]["ours"]["gesture_rule_agreement"] == {"ycb": 0.5, "thin": 1.0, "all": 2 / 3}
    assert evaluation.headline(s)["gesture_rule_agreement"]["ycb"] == 0.5


def test_lever_ablation_executes_each_variant_first_choice(cfg, checkpoints, tmp_path):
    torch.manual_seed(1)
    other = tmp_path / "canonical.pt"
    save_checkpoint(other, DGQNN(view_cell_m=0.004),
                    schedule.TrainConfig(lr=0.01, batch_size=8, epochs=1, momentum=0.0))
    variants = {"paper": str(checkpoints / "dgqnn.pt"), "canonical": str(other)}
    srcs = {"thin": evaluation.set_sources("thin")[:2]}
    a = evaluation.ablation_study(srcs, cfg, variants, trials=1, progress=False)
    b = evaluation.ablation_study(srcs, cfg, variants, trials=1, progress=False)
    assert a.drop(columns=[]).equals(b) and len(a) == 4
    gsnn = replace(cfg, planner=replace(cfg.planner, gesture_choice="gsnn"))
    g = evaluation.ablation_study(srcs, gsnn, variants, trials=1, progress=False)
    assert (g.groupby("object")["gesture"].nunique() == 1).all()  # the GSNN's gesture, whatever the variant
    assert list(dict.fromkeys(a["variant"])) == ["paper", "canonical"]
    t = evaluation.ablation_table(a)
    assert list(t.index) == ["paper", "canonical"] and (t["placements"] == 2).all()
    assert evaluation.ablation_study(srcs, cfg, {}, progress=False).empty


def test_planner_selection_judges_both_additions_on_the_same_development_placements(cfg, checkpoints):
    """The development sets' verdict on the CEM refinement (against ours_argmax) and the on-policy
    round (against ours_round0): the same placements of the YCB development objects and the thin
    development set (never a test object), paired by placement; bad input is refused clearly."""
    from dyngrasp.sim import testsets

    with pytest.raises(ValueError, match="selection trials"):
        evaluation.planner_selection(cfg, 0)
    rows, sel = evaluation.planner_selection(cfg, 1, max_objects=2, progress=False)
    dev = set(testsets.test_set_names(testsets.DEVELOPMENT_SET)) | set(testsets.test_set_names("thin_dev"))
    assert set(rows["object"]) <= dev and set(rows["test_set"]) == set(testsets.DEVELOPMENT_SETS)
    assert not set(rows["object"]) & (set(testsets.test_set_names("ycb")) | set(testsets.test_set_names("thin")))
    assert sel["n_placements"] == 4 and all(sel[m]["n_trials"] == 4 for m in evaluation.SELECTION_METHODS)
    assert {w: v["n_placements"] for w, v in sel["sets"].items()} == {"ycb_dev": 2, "thin_dev": 2}
    assert set(evaluation.SELECTION_COMPARISONS) == {"refinement", "onpolicy", "outcome_gesture"}
    for name, (without, with_) in evaluation.SELECTION_COMPARISONS.items():
        c = sel["comparisons"][name]
        a = rows[rows.method == without].set_index(["test_set", "object", "trial"])["success"]
        b = rows[rows.method == with_].set_index(["test_set", "object", "trial"])["success"]
        assert (c["without"], c["with"]) == (without, with_) and len(a) == len(b) == 4
        assert c["lost"] == int((a & ~b).sum()) and c["gained"] == int((~a & b).sum())
        assert c["supported"] == (c["gained"] > c["lost"] and c["p_paired"] < evaluation.PAIRED_ALPHA)
        assert c["rejected"] == (c["lost"] > c["gained"] and c["p_paired"] < evaluation.PAIRED_ALPHA)
        assert sum(b["lost"] for b in c["by_set"].values()) == c["lost"]
        assert sum(b["gained"] for b in c["by_set"].values()) == c["gained"]
    assert sel["ours"]["n_successes"] == sum(v["ours"]["n_successes"] for v in sel["sets"].values())


def test_draw_spread_replans_the_same_placements_with_independent_draws(cfg, checkpoints):
    """Further candidate draws: the same placements and pushes, other candidates; draw 0 is the
    reported evaluation itself; the summary is computed from the rows; bad input is refused."""
    srcs = {"thin": evaluation.set_sources("thin")[:2]}
    reported, _ = evaluation.evaluate(srcs, cfg, progress=False)
    rows, sp = evaluation.draw_spread(srcs, cfg, reported, 2, ("ours", "random"), progress=False)
    assert sp["draws"] == 3 and sorted(set(rows["draw"])) == [0, 1, 2]
    keep = ["object", "trial", "x0", "y0", "yaw0"]
    for d in (1, 2):
        a = rows[rows["draw"] == 0].sort_values(["method", "object", "trial"]).reset_index(drop=True)
        b = rows[rows["draw"] == d].sort_values(["method", "object", "trial"]).reset_index(drop=True)
        assert a[keep].equals(b[keep])  # the same placements
        planned = a["u_x"].notna() & b["u_x"].notna()
        u = [c for c in a.columns if c.startswith("u_")]  # the action (a coordinate may sit at its bound in both)
        assert (a.loc[planned, u] != b.loc[planned, u]).any(axis=1).all()  # other candidates
    again, _ = evaluation.evaluate(srcs, replace(cfg, methods=("ours", "random"), draw=1), progress=False)
    d1 = rows[rows["draw"] == 1].drop(columns="draw").reset_index(drop=True)
    untimed = [c for c in again.columns if "time" not in c]
    pd.testing.assert_frame_equal(d1[untimed], again[untimed])  # a draw is reproducible
    for m in ("ours", "random"):
        v = sp["methods"][m]["thin"]
        want = [rows[(rows.method == m) & (rows.draw == d)]["success"].mean() for d in range(3)]
        assert v["rates"] == pytest.approx(want) and v["n_trials"] == 2
        assert v["min"] == min(want) and v["max"] == max(want) and v["mean"] == pytest.approx(sum(want) / 3)
    c = sp["pairs"]["thin"]["random"]
    diff = [a - b for a, b in zip(sp["methods"]["ours"]["thin"]["rates"], sp["methods"]["random"]["thin"]["rates"])]
    assert c["ours_above"] == sum(x > 0 for x in diff) and c["ours_below"] == sum(x < 0 for x in diff)
    with pytest.raises(ValueError, match="spread draws"):
        evaluation.draw_spread(srcs, cfg, reported, 0, ("ours",))
    with pytest.raises(ValueError, match="draws random numbers"):
        evaluation.draw_spread(srcs, cfg, reported, 1, ("centroid",))
    with pytest.raises(ValueError, match="not in the reported"):
        evaluation.draw_spread(srcs, cfg, reported, 1, ("static",))
    with pytest.raises(ValueError, match="draw must be"):
        replace(cfg, draw=-1)


def test_planner_selection_says_clearly_when_no_development_object_builds(cfg, monkeypatch):
    def broken(self, seed=0):
        raise ValueError("broken mesh")

    monkeypatch.setattr(evaluation.ObjectSource, "build", broken)
    with pytest.raises(ValueError, match="no development object could be built.*broken mesh"):
        evaluation.planner_selection(cfg, 1, max_objects=1, progress=False)


def test_the_paper_method_plans_with_its_own_networks_and_planners_load_lazily(cfg, checkpoints, tmp_path):
    """`paper` reads the networks trained as published; a stage that plans with `ours` only never
    reads the other methods' checkpoints."""
    p = config.load_params()
    e = EvalConfig.from_params(p)
    assert "paper" in e.methods and e.paper_gsnn_checkpoint == p["evaluate"]["paper_gsnn_checkpoint"]
    assert e.paper_dgqnn_checkpoint == p["evaluate"]["paper_dgqnn_checkpoint"]
    missing = replace(cfg, methods=("paper", "ours"), paper_gsnn_checkpoint=str(tmp_path / "none.pt"),
                      paper_dgqnn_checkpoint=str(tmp_path / "none.pt"))
    pls = evaluation.Planners(missing)
    assert pls["ours"] is pls["ours"] and set(pls) == {"ours", "ours_argmax"}
    # ours refines by CEM; ours_argmax is the same networks without it
    assert pls["ours"].config.cem_iterations == cfg.cem_iterations > 0 == pls["ours_argmax"].config.cem_iterations
    assert pls["ours"].dgqnn is pls["ours_argmax"].dgqnn and pls["ours"].gsnn is pls["ours_argmax"].gsnn
    with pytest.raises(FileNotFoundError):
        pls["paper"]
    with pytest.raises(KeyError, match="no planner"):
        pls["magic"]
    torch.manual_seed(1)
    save_checkpoint(tmp_path / "pg.pt", GSNN(), schedule.GSNN_TABLE2)
    save_checkpoint(tmp_path / "pd.pt", DGQNN(), schedule.DGQNN_TABLE2)
    ok = replace(cfg, methods=("paper", "ours"), paper_gsnn_checkpoint=str(tmp_path / "pg.pt"),
                 paper_dgqnn_checkpoint=str(tmp_path / "pd.pt"))
    pls = evaluation.Planners(ok)
    assert pls["paper"].dgqnn is not pls["ours"].dgqnn and pls["paper"].dgqnn.view == 0
    # the paper's method picks the gesture by the GSNN, whatever ours' choice
    assert (pls["paper"].config.gesture_choice, pls["ours"].config.gesture_choice) == ("gsnn", cfg.gesture_choice)
    rows = evaluation.run_trial((evaluation.set_sources("unseen")[0], ok, 0, 0, 0))
    assert [r["method"] for r in rows] == ["paper", "ours"] and len({(r["x0"], r["yaw0"]) for r in rows}) == 1


def test_each_method_plans_from_its_own_stream_whatever_the_vocabulary_order(monkeypatch):
    """A method's candidate draws come from the stream numbered by ``PLAN_STREAM_IDS[method]``
    (``run_trial``): the numbers the committed evaluation was drawn with, fixed per name, unique, and
    independent of the order (or the length) of ``METHODS``; an unknown name is refused."""
    from dyngrasp.evaluate import methods

    assert methods.PLAN_STREAM_IDS == {"paper": 0, "ours_argmax": 1, "ours_gsnn_gesture": 2, "ours_round0": 3,
                                       "random": 4, "centroid": 5, "static": 6, "ours": 7}
    assert set(methods.PLAN_STREAM_IDS) == set(methods.METHODS)
    assert len(set(methods.PLAN_STREAM_IDS.values())) == len(methods.PLAN_STREAM_IDS)
    assert set(methods.PLANNER_METHODS) <= set(methods.METHODS)
    before = {m: methods.plan_stream_id(m) for m in methods.METHODS}
    monkeypatch.setattr(methods, "METHODS", ("static",) + tuple(reversed(methods.METHODS[:-1])))
    assert {m: methods.plan_stream_id(m) for m in methods.METHODS} == before
    with pytest.raises(ValueError, match="unknown evaluation method 'magic'"):
        methods.plan_stream_id("magic")


def test_write_trials_keeps_the_wall_times_apart(tmp_path):
    """The trial file holds no wall time (a re-run writes the same bytes); the times file holds
    them with the columns that name each row."""
    df = pd.DataFrame({"test_set": ["thin", "thin"], "object": ["a", "b"], "trial": [0, 1], "method": ["ours"] * 2,
                       "draw": [0, 1], "success": [True, False], "Q": [0.1234567891, 0.5],
                       "plan_time_s": [0.01, 0.02], "time_settle_s": [0.5, 0.6], "timeout": [1.0, 2.0]})
    assert evaluation.time_columns(df) == ["plan_time_s", "time_settle_s"]
    evaluation.write_trials(df, tmp_path / "t.csv", tmp_path / "times" / "t.csv")
    rows, times = pd.read_csv(tmp_path / "t.csv"), pd.read_csv(tmp_path / "times" / "t.csv")
    assert list(rows.columns) == ["test_set", "object", "trial", "method", "draw", "success", "Q", "timeout"]
    assert rows["Q"].tolist() == [0.123457, 0.5]
    assert list(times.columns) == ["test_set", "object", "trial", "method", "draw", "plan_time_s", "time_settle_s"]
    evaluation.write_trials(df, tmp_path / "u.csv")
    assert (tmp_path / "u.csv").read_bytes() == (tmp_path / "t.csv").read_bytes()


def test_ours_chooses_the_gesture_by_outcome_and_the_gsnn_variant_by_the_gsnn(cfg, checkpoints):
    """`ours` (gesture_choice outcome) and `ours_gsnn_gesture` run on the same placement with the same
    networks (loaded once); ours executes the gesture of the best-scored action over all three
    gestures, the variant the GSNN's argmax; adding the variant changes nothing of ours' trial."""
    from dyngrasp.sim import gestures

    evaluation.PLANNER_CACHE.clear()  # what the process has loaded so far is not this test's
    assert cfg.gesture_choice == "outcome"
    both = replace(cfg, methods=("ours", "ours_gsnn_gesture"))
    rows = evaluation.run_trial((evaluation.set_sources("unseen")[0], both, 0, 0, 0))
    assert [r["method"] for r in rows] == ["ours", "ours_gsnn_gesture"]
    assert len({(r["x0"], r["yaw0"]) for r in rows}) == 1
    ours, gsnn = rows
    assert ours["gesture"] in gestures.GESTURES and ours["failure"] != "planning_failed"
    pls = evaluation.planners(both)
    assert set(pls) == {"ours", "ours_argmax", "ours_gsnn_gesture"}
    assert pls["ours"].gsnn is pls["ours_gsnn_gesture"].gsnn and pls["ours"].dgqnn is pls["ours_gsnn_gesture"].dgqnn
    assert (pls["ours"].config.gesture_choice, pls["ours_gsnn_gesture"].config.gesture_choice) == ("outcome", "gsnn")
    assert pls["ours"].config.cem_iterations == pls["ours_gsnn_gesture"].config.cem_iterations == cfg.cem_iterations
    alone = evaluation.run_trial((evaluation.set_sources("unseen")[0], replace(cfg, methods=("ours",)), 0, 0, 0))[0]
    drop = ("wall_time_s", "plan_time_s", "timings")
    assert {k: v for k, v in alone.items() if k not in drop and not k.startswith("time_")} == \
        {k: v for k, v in ours.items() if k not in drop and not k.startswith("time_")}
    # the choice has one home, the planner's configuration: the paper's method keeps the GSNN's gesture
    assert cfg.gesture_choice == cfg.planner.gesture_choice
    with pytest.raises(ValueError, match="gesture_choice must be one of"):
        replace(cfg, planner=replace(cfg.planner, gesture_choice="rule"))
    with pytest.raises(TypeError):
        replace(cfg, gesture_choice="gsnn")  # not a field of its own


@pytest.mark.parametrize("edit, message", [
    (lambda e: e.update(methods=["ours", "magic"]), "evaluate.methods must be a non-empty list of paper, ours"),
    (lambda e: e.update(methods=[]), "evaluate.methods must be a non-empty list"),
    (lambda e: e.update(sets=["moon"]), "evaluate.sets must be a non-empty list of unseen, ycb, thin"),
    (lambda e: e.update(spread_methods=["centroid"]), "evaluate.spread_methods must be .*draw random numbers"),
    (lambda e: e.update(spread_sets=["moon"]), "evaluate.spread_sets must be"),
    (lambda e: e.update(gesture_choice="rule"), "evaluate.gesture_choice must be one of gsnn, outcome, got 'rule'"),
])
def test_the_evaluation_refuses_names_it_does_not_know(edit, message):
    """params ``evaluate`` is checked against the evaluation's vocabulary where the vocabulary lives (the
    stages that never evaluate do not depend on it); every default name passes."""
    import copy

    from dyngrasp.infra.checks import ParamsError

    params = config.load_params()
    evaluation.check_params(params["evaluate"])
    bad = copy.deepcopy(params)
    edit(bad["evaluate"])
    config.validate(bad)  # the numbers are the loader's; the names are not
    with pytest.raises(ParamsError, match=message):
        EvalConfig.from_params(bad)
