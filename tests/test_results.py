"""RESULTS.md against the metric files, the README's summary against RESULTS.md, the paper's
numbers in one place, timings apart from the result metrics."""
import json
import re
import subprocess
from pathlib import Path

import pytest

from dyngrasp.evaluate import evaluation
from dyngrasp.report import published, results

REPO = Path(__file__).resolve().parents[1]
NUMBER = re.compile(r"-?\d[\d,]*\.?\d*")


def _table(md: str) -> list[dict]:
    """The first Markdown table of ``md`` as dicts by column."""
    lines, started = [], False
    for ln in md.splitlines():
        if ln.startswith("|"):
            started = True
            if ln.startswith("| "):
                lines.append(ln)
        elif started:
            break
    head = [c.strip() for c in lines[0].strip().strip("|").split("|")]
    return [dict(zip(head, (c.strip() for c in ln.strip().strip("|").split("|")))) for ln in lines[1:]
            if not set(ln) <= set("|- ")]


def _numbers(text: str) -> list[tuple[float, int]]:
    """Numbers in a cell with their decimals, before any '(n=...)' or parenthesised remark
    that follows the value."""
    text = re.sub(r"\(n=\d+\)", "", text)
    text = re.sub(r"\((analytic|static planner)\)", "", text)
    out = []
    for m in NUMBER.finditer(text):
        s = m.group().replace(",", "")
        out.append((float(s), len(s.split(".")[1]) if "." in s else 0))
    return out


def _scale(cell: str) -> float:
    if cell.rstrip().endswith("%") or " % " in cell:
        return 100.0
    if re.search(r"\bms\b", cell):
        return 1000.0
    if re.search(r"\bmin\b", cell):
        return 1 / 60
    return 1.0


def _flat(v):
    return [float(x) for x in v] if isinstance(v, list) else [float(v)]


def check_results(md: str, root: Path) -> int:
    """Assert every reproduced number in ``md`` equals its metric key under ``root``; returns
    how many numbers were checked."""
    rows = _table(md)
    assert rows, "RESULTS.md has no table"
    checked = 0
    for r in rows:
        src = r["source (file: key)"].strip("`")
        if src == "-":
            assert not _numbers(r["reproduced"]) or "not" in r["reproduced"], r
            continue
        values = []
        for part in src.split("; "):
            f, key = part.split(": ")
            data = json.loads((root / f).read_text())
            assert results.lookup(data, key) is not None or key.split(".")[-1] in json.dumps(data), \
                f"{f} has no key {key}"
            v = results.lookup(data, key)
            if v is not None:  # null: not measured in this run (the row says so)
                values += _flat(v)
        shown = _numbers(r["reproduced"])
        if not shown:
            assert "not" in r["reproduced"] or "no " in r["reproduced"], r
            continue
        scale = _scale(r["reproduced"])
        for (num, decimals), v in zip(shown, values):
            tol = 0.5 * 10 ** -decimals + 1e-9
            assert abs(num - v * scale) <= tol, f"{r['claim']}: RESULTS.md shows {num}, {src} holds {v}"
            checked += 1
        # a further cited key's number stands in the verdict (e.g. a same-workload estimate)
        in_verdict = _numbers(r["verdict"])
        v_scale = _scale(r["verdict"])
        for v in values[len(shown):]:
            assert any(abs(num - v * v_scale) <= 0.5 * 10 ** -d + 1e-9 for num, d in in_verdict), \
                f"{r['claim']}: {v} of {src} is neither in the reproduced cell nor in the verdict"
            checked += 1
    return checked


def test_every_number_in_results_equals_its_metric_key():
    md = (REPO / "RESULTS.md").read_text()
    assert check_results(md, REPO) >= 15
    claims = {r["claim"] for r in _table(md)}
    for c in results.SUMMARY_CLAIMS:
        assert any(k == c or k.startswith(c + " (") for k in claims), c


def test_hand_section_shows_every_acceptance_row(tmp_path):
    """The hand's section lists every acceptance row of metrics/hand.json with its value, n and
    verdict, and counts the reached ones from them."""
    acc = [{"measure": "cards: sampled-action success", "value": 0.0333, "n": 3000, "target": 0.05,
            "verdict": "not reached"},
           {"measure": "precision: smallest tip gap with the pads facing each other [m]", "value": 0.0399, "n": 21,
            "target": 0.03, "verdict": "not reached"},
           {"measure": "labels equal at half the timestep: small", "value": 1.0, "n": 60, "target": 0.95,
            "verdict": "no successes", "shifted_agreement": 0.9833, "ci95": [0.94, 1.0]},
           {"measure": "precision pinch of small objects: normal force per side, held after the lift (median) [N]",
            "value": 0.598, "n": 71, "target": 2.0833, "verdict": "not reached"}]
    (tmp_path / "metrics").mkdir()
    (tmp_path / "metrics" / "hand.json").write_text(json.dumps({"acceptance": acc}))
    md = results.hand_section(tmp_path)
    assert "0 of 4 criteria reached" in md
    assert "| cards: sampled-action success | 3.3 % | 3000 | 5.0 % | not reached |" in md
    assert "| 4.0 cm | 21 | 3.0 cm | not reached |" in md
    assert "| 100.0 % [94.0, 100.0] % | 60 | 95.0 % | no successes |" in md  # an agreement with its interval
    assert "| 0.60 N | 71 | 2.08 N | not reached |" in md  # a force in newtons, not a fraction
    assert "small 98.3 % (at half the timestep 100.0 %)" in md  # the grasps' own sensitivity beside the timestep row
    assert results.hand_section(tmp_path / "nothing") == ""
    committed = json.loads((REPO / "metrics" / "hand.json").read_text())["acceptance"]
    assert results.hand_section(REPO) in (REPO / "RESULTS.md").read_text()
    assert len(committed) == results.hand_section(REPO).count("\n| ") - 1


def test_the_check_catches_a_stale_number(tmp_path):
    md = (REPO / "RESULTS.md").read_text()
    row = next(r for r in _table(md) if r["claim"] == "Grasp success, YCB test50")
    stale = md.replace(f"| {row['reproduced']} |", "| 12.3 % (n=1) |", 1)
    with pytest.raises(AssertionError):
        check_results(stale, REPO)


def test_results_are_current_with_the_metric_files():
    """RESULTS.md's table is what dyngrasp.report.results makes from the committed files."""
    md = (REPO / "RESULTS.md").read_text()
    assert results.markdown_table(results.rows(REPO)) in md


def test_readme_summary_agrees_with_results():
    readme = (REPO / "README.md").read_text()
    block = results.readme_summary((REPO / "RESULTS.md").read_text())
    assert block in readme, "README's results summary is stale: python -m dyngrasp.report.results --readme"
    assert readme.index(results.README_BEGIN) < readme.index("## Set-up"), "the README opens with the results"


def test_verdicts_follow_the_numbers(tmp_path):
    (tmp_path / "metrics").mkdir()
    ev = {"ycb_success_rate": 0.95, "ycb_ci95": [0.93, 0.97], "ycb_trials": 400,
          "unseen_success_rate": 0.5, "unseen_ci95": [0.4, 0.6], "unseen_trials": 100,
          "thin_success_rate": 0.9, "thin_ci95": [0.8, 1.0], "thin_trials": 20}
    (tmp_path / "metrics" / "evaluation.json").write_text(json.dumps(ev))
    rs = {r.claim: r for r in results.rows(tmp_path)}
    assert rs["Grasp success, YCB test50"].kind == results.REPRODUCED
    assert rs["Grasp success, unseen objects"].kind == results.NOT_REPRODUCED
    assert rs["Grasp success, unseen objects"].verdict.startswith("43.4 points short")
    assert rs["Grasp success, thin objects"].kind == results.REPRODUCED  # 100 % lies in [0.8, 1.0]
    assert rs["Grasp success, thin objects"].verdict == "the paper's value lies in the interval"
    assert rs["GSNN test accuracy"].reproduced == "not measured" and rs["GSNN test accuracy"].kind == results.NOT_MEASURED


def test_every_row_has_a_verdict_type_and_the_summary_counts_only_the_papers_claims():
    rs = results.rows(REPO)
    assert all(r.kind in results.KINDS for r in rs)
    t = results.tally(rs)
    sentence = results.tally_sentence(rs)
    n_paper = sum(t[k] for k in results.PAPER_KINDS)
    assert sentence.startswith(f"Of the paper's {n_paper} claims in this table, {t[results.REPRODUCED]} reproduced")
    assert n_paper < len(rs)  # consistency checks and this artifact's own claims are left out
    with pytest.raises(ValueError, match="verdict type"):
        results.Row("c", "p", "r", "", "reached", "v", "", "")


def test_unlike_workloads_are_not_comparable():
    rs = {r.claim: r for r in results.rows(REPO)}
    for claim, r in rs.items():
        if claim.startswith("Planning time") and "(no paper value)" not in r.paper:
            assert r.kind in (results.NOT_COMPARABLE, results.NOT_MEASURED), claim
        if claim.startswith("Q1"):
            assert "executed" in claim or "planned" in claim, claim  # like with like
    assert rs["DGQNN training time (the final training run)"].kind == results.NOT_COMPARABLE
    assert rs["Prism: static grasps not force closure below mu = sqrt(3)/3"].kind == results.CONSISTENCY


def test_rows_on_few_trials_say_so(tmp_path):
    (tmp_path / "metrics").mkdir()
    (tmp_path / "metrics" / "q1.json").write_text(json.dumps({
        "prism_ours_q1_after_lift_mean_successful": 0.2, "prism_ours_success_rate": 0.2, "prism_trials": 20,
        "prism_ours_resting_face_contact_fraction_successful": 0.75}))
    rs = {r.claim: r for r in results.rows(tmp_path)}
    r = rs["Prism: Q1 of the dynamic grasp (held grasps, after the lift)"]
    assert "(n=4)" in r.reproduced and "rests on 4 trials (fewer than 20)" in r.verdict


def test_published_numbers_live_in_one_file():
    assert published.value("ycb_success_rate") == 0.92 and published.value("q1_ours") == 0.31
    assert {r["method"] for r in published.table3_rows()} >= {"Liu et al. (2019), published"}
    with pytest.raises(KeyError):
        published.value("no_such_claim")
    typed = re.compile(r"0\.934|93\.4|0\.92\b|0\.41\b|0\.31\b|0\.23\b|0\.99\b|\(-2\.8, 1\)|60[,_]000|300[,_]000")
    for nb in sorted((REPO / "notebooks").glob("*.ipynb")):
        src = "".join("".join(c["source"]) for c in json.loads(nb.read_text())["cells"] if c["cell_type"] == "code")
        assert not typed.findall(src), f"{nb.name} types a published number: {typed.findall(src)}"
    # the library: the distinctive published values only (layout fractions like 0.92 are not claims)
    claims = re.compile(r"0\.934|93\.4|\(-2\.8, 1\)|60[,_]000|300[,_]000|0\.41 s|Q1 0\.31|0\.99\b")
    for f in ("report/figures.py", "report/results.py", "report/plotting.py", "evaluate/evaluation.py",
              "studies/comparison.py"):
        src = (REPO / "dyngrasp" / f).read_text()
        assert not claims.findall(src), f"dyngrasp/{f} types a published number: {claims.findall(src)}"


# wall-time keys (simulated durations, "sim_", are results: deterministic)
TIMING_KEY = re.compile(r"(wall|(?<!sim_)time_s$|_per_s(?![a-z])|per_s_|planning_time|samples_per|train_s$|_ms$|^median_s$|^p95_s$)")


def _keys(d, prefix=""):
    if isinstance(d, dict):
        for k, v in d.items():
            yield prefix + k
            yield from _keys(v, prefix + k + ".")


# issue 14's metric contract names the GPU rate in the equivalence file (null without a GPU); every
# other rate, that one included, is in timings/gpu_equivalence.json
CONTRACT_KEYS = {("gpu_equivalence.json", "gpu_episodes_per_s")}


def test_result_metric_files_hold_no_wall_times():
    for f in sorted((REPO / "metrics").glob("*.json")):
        bad = [k for k in _keys(json.loads(f.read_text())) if TIMING_KEY.search(k.split(".")[-1])
               and (f.name, k) not in CONTRACT_KEYS]
        assert not bad, f"{f.name} holds wall times (they belong in timings/): {bad[:5]}"
    for f in ("data.json", "gsnn.json", "dgqnn.json", "evaluation.json", "planner_benchmark.json"):
        assert "cpu" in json.loads((REPO / "timings" / f).read_text())


def test_checkpoints_are_tracked_by_git():
    if subprocess.run(["git", "rev-parse", "--git-dir"], cwd=REPO, capture_output=True).returncode != 0:
        pytest.skip("not a git checkout")
    out = subprocess.run(["git", "ls-files", "models"], cwd=REPO, capture_output=True, text=True).stdout.split()
    assert {"models/gsnn.pt", "models/dgqnn.pt"} <= set(out)
    for f in out:
        assert (REPO / f).stat().st_size < 1_000_000, f


def test_stage_records_in_pipeline_order(tmp_path):
    from dyngrasp.report import results
    from dyngrasp.infra.timings import write_timings

    with pytest.raises(FileNotFoundError, match="stage records"):
        results.stage_records(tmp_path)
    for name, s in (("evaluate", 30.0), ("world", 10.0), ("figures", 5.0), ("hand", 20.0)):
        write_timings(tmp_path / "timings" / "stages" / f"{name}.json",
                      {"stage": name, "wall_s": s, "peak_rss_bytes": 1, "computed_at": "2026-12-18T00:00:00+00:00"})
    assert list(results.stage_times(tmp_path).items()) == [("world", 10.0), ("hand", 20.0), ("evaluate", 30.0)]


def _rate(s, n):
    lo, hi = results.wilson_interval(s, n)
    return {"success_rate": s / n, "n_trials": n, "n_successes": s, "ci95": [lo, hi]}


def test_every_method_on_every_set_and_the_shortfalls(tmp_path):
    """The comparison section shows every baseline on every set, says which comparisons hold (intervals
    apart) from the numbers, and lists the shortfalls with n and their source keys."""
    methods = {
        "ours": {"unseen": {**_rate(60, 100), "by_gesture": {"precision": _rate(1, 12), "power": _rate(59, 88)}},
                 "thin": _rate(20, 80), "gesture_rule_agreement": {"unseen": 0.2, "thin": 0.1}},
        "ours_gsnn_gesture": {"unseen": _rate(55, 100), "thin": _rate(15, 80),
                              "gesture_rule_agreement": {"unseen": 0.7, "thin": 0.8}},
        "centroid": {"unseen": _rate(57, 100), "thin": _rate(8, 80)},
        "static": {"unseen": _rate(20, 100), "thin": _rate(1, 80)},
        "ours_argmax": {"unseen": _rate(80, 100), "thin": _rate(30, 80)},
    }
    (tmp_path / "metrics").mkdir()
    (tmp_path / "metrics/evaluation.json").write_text(json.dumps(
        {"methods": methods, "candidate_study": {"thin": {"placements": 10, "top1_success": 0.2, "oracle_any_executed": 0.9}}}))
    (tmp_path / "metrics/dgqnn.json").write_text(json.dumps({"test_accuracy": 0.89, "positive_rate": 0.11, "roc_auc": 0.9}))
    (tmp_path / "metrics/gsnn.json").write_text(json.dumps({"test_accuracy": 0.95}))
    sec = results.comparison_section(tmp_path)
    rows = _table(sec)
    assert {(r["set"], r["method"]) for r in rows} == {
        (w, results.METHOD_LABELS[m]) for w in ("unseen", "thin")
        for m in ("ours", "centroid", "static", "ours_argmax", "ours_gsnn_gesture")}
    by = {(r["set"], r["method"]): r for r in rows}
    assert by[("unseen", results.METHOD_LABELS["static"])]["ours against it"] == "ours above it, intervals apart"
    assert by[("unseen", results.METHOD_LABELS["centroid"])]["ours against it"] == "ours and it not separated (the intervals overlap)"
    assert by[("unseen", results.METHOD_LABELS["ours_argmax"])]["ours against it"] == "ours below it, intervals apart"
    assert by[("unseen", results.METHOD_LABELS["static"])]["ours minus it"] == "+40.0 points"
    assert "paired: ours gains / loses (sign test)" not in rows[0]  # not measured: no column
    sentence = sec.split("\n\n")[1]
    assert "below, with the intervals apart: ours without CEM (argmax) on unseen" in sentence
    assert "centroid heuristic on unseen" in sentence.split("overlap):")[1]
    short = sec.split("## Where the method falls short")[1]
    assert "ours, precision gesture chosen, unseen | 8.3 % (1 of 12)" in short
    # a gesture the planner never chose is a row of its own, with how often the others were chosen
    assert "ours, gestures never chosen, unseen | medium wrap |  | of 100 trials; chosen: power 88, precision 12" in short
    # the GSNN's agreement with the rule: of the variant with the GSNN's gesture (ours chooses by outcome)
    assert "methods.ours_gsnn_gesture.gesture_rule_agreement.thin" in short and "| 80.0 % |" in short
    assert "fewer than 20" in short.split("first choice succeeds, thin")[1].split("\n")[0]
    assert "always predicting failure: 89.0 %" in short
    # paired by placement (the evaluate stage's paired_with_ours): a column of its own
    ev = json.loads((tmp_path / "metrics/evaluation.json").read_text())
    ev["paired_with_ours"] = {"centroid": {"unseen": {"gained": 9, "lost": 6, "p_paired": 0.61}}}
    (tmp_path / "metrics/evaluation.json").write_text(json.dumps(ev))
    by = {(r["set"], r["method"]): r for r in _table(results.comparison_section(tmp_path))}
    assert by[("unseen", results.METHOD_LABELS["centroid"])]["paired: ours gains / loses (sign test)"] == "+9 / -6, p = 0.61"
    assert by[("thin", results.METHOD_LABELS["centroid"])]["paired: ours gains / loses (sign test)"] == ""
    ev["paired_with_ours"]["static"] = {"unseen": {"gained": 30, "lost": 2, "p_paired": 1e-7},
                                        "thin": {"gained": 1, "lost": 12, "p_paired": 0.003}}
    (tmp_path / "metrics/evaluation.json").write_text(json.dumps(ev))
    sentence = results.comparison_section(tmp_path).split("\n\n")[1]
    assert sentence.endswith(
        "ours gains more trials than it loses against: static (GraspIt!-style) on unseen; loses more than it gains "
        "against: static (GraspIt!-style) on thin; not separated: centroid heuristic on unseen.")
    assert results.paired_sentence(None) == "" and results.paired_sentence({}) == ""


def test_readme_summary_takes_only_the_claims_table_and_the_profile_table():
    md = ("# R\n\n| claim | paper | reproduced | CI | type | verdict |\n|---|---|---|---|---|---|\n"
          "| GSNN test accuracy | 99 % | 95 % | [94, 96] % | not reproduced | short |\n\n"
          "## Run times\n\n| profile | time |\n|---|---|\n| smoke | 3 min |\n\nPer stage:\n\n"
          "| stage | wall |\n|---|---|\n| hand | 14 |\n\n## Spread\n\n| GSNN test accuracy | 1500 | 96 % |\n")
    block = results.readme_summary(md)
    assert block.count("GSNN test accuracy") == 1 and "| smoke | 3 min |" in block
    assert "| hand | 14 |" not in block and "1500" not in block
    assert results.first_table("no table here") == []


def test_deviations_from_the_paper_come_from_the_metric_files(tmp_path):
    (tmp_path / "metrics").mkdir()
    lever = {"all": 0.5, "placements": 80.0}
    ev = {"unseen_success_rate": 0.6, "unseen_trials": 160, "ycb_success_rate": 0.7, "ycb_trials": 400,
          "paper_headline": {"ycb_success_rate": 0.55, "ycb_trials": 400},
          "ours_argmax_headline": {"ycb_success_rate": 0.66, "ycb_trials": 400},
          "planner_selection": {
              "n_placements": 608, "cem_iterations": 3, "gesture_choice": "outcome",
              "sets": {"ycb_dev": {"n_placements": 448}, "thin_dev": {"n_placements": 160}},
              "ours_argmax": {"success_rate": 0.654, "ci95": [0.609, 0.697]},
              "ours": {"success_rate": 0.728, "ci95": [0.685, 0.767]},
              "ours_round0": {"success_rate": 0.70, "ci95": [0.66, 0.74]},
              "comparisons": {
                  "refinement": {"without": "ours_argmax", "lost": 23, "gained": 56, "p_paired": 0.00026,
                                 "supported": True, "by_set": {"ycb_dev": {"lost": 20, "gained": 50},
                                                               "thin_dev": {"lost": 3, "gained": 6}}},
                  "onpolicy": {"without": "ours_round0", "lost": 30, "gained": 35, "p_paired": 0.62,
                               "supported": False, "by_set": {"ycb_dev": {"lost": 20, "gained": 30},
                                                             "thin_dev": {"lost": 10, "gained": 5}}},
                  "outcome_gesture": {"without": "ours_gsnn_gesture", "with": "ours", "lost": 12, "gained": 40,
                                      "p_paired": 0.0001, "supported": True, "rejected": False,
                                      "by_set": {"ycb_dev": {"lost": 10, "gained": 30},
                                                 "thin_dev": {"lost": 2, "gained": 10}}}},
              "ours_gsnn_gesture": {"success_rate": 0.681, "ci95": [0.643, 0.717]}},
          "ours_gsnn_gesture_headline": {"ycb_success_rate": 0.64, "ycb_trials": 400},
          "paired_with_ours": {"ours_gsnn_gesture": {"all": {"gained": 33, "lost": 11, "p_paired": 0.0}}},
          "lever_ablation": {"canonical view": lever, "+ balanced loss": {"all": 0.65, "placements": 80.0}}}
    (tmp_path / "metrics" / "evaluation.json").write_text(json.dumps(ev))
    (tmp_path / "metrics" / "gsnn.json").write_text(json.dumps({
        "view_cell_m": 0.006, "epochs": 60, "momentum": 0.9, "flip_augment": True, "test_accuracy": 0.95,
        "n_test": 1500, "paper_method_test_accuracy": 0.93,
        "input_ablation_test_accuracy": {"pooled_depth": 0.94, "canonical": 0.95}}))
    (tmp_path / "metrics" / "dgqnn.json").write_text(json.dumps({
        "view_cell_m": 0.004, "class_weight": "balanced", "lr": 0.01, "epochs": 20, "members": 3, "kappa": 0.5}))
    rows = {r[0]: r for r in results.deviation_rows(results.Sources(tmp_path))}
    assert rows["the whole method"][3].startswith("success, the paper's method as published: YCB test50 55.0 % "
                                                  "(n = 400); ours: unseen 60.0 % (n = 160) / YCB test50 70.0 % (n = 400)")
    assert "93.0 %" in rows["GSNN schedule"][3] and "95.0 %" in rows["GSNN schedule"][3]
    assert rows["DGQNN loss"][3] == ("first choice: unweighted 50.0 % [39.3, 60.7] % (n = 80), "
                                     "weighted 65.0 % [54.1, 74.5] % (n = 80)")
    assert rows["DGQNN schedule"][3].startswith("first choice: Table 2 not measured")
    assert rows["DGQNN ensemble"][2] == "3 networks scored by mean - 0.5 std"
    assert rows["GSNN schedule"][1] == "lr 0.01, batch 64, 30 epochs, momentum 0.5 (Table 2)"  # schedule.GSNN_TABLE2
    assert rows["DGQNN schedule"][1] == "lr 1e-4, batch 100, 100 epochs (Table 2)"
    assert rows["planning"][2] == "the same, then 3 rounds of cross-entropy refinement (GQ-CNN's CEM)"
    assert rows["planning"][3] == (
        "success without the refinement (`ours_argmax`): YCB test50 66.0 % (n = 400); on the development objects "
        "(YCB outside test50, 448; thin development set, 160 placements, the same for every method) the argmax holds "
        "65.4 % [60.9, 69.7] % and the refinement 72.8 % [68.5, 76.7] %; the refinement gains 56 placements and loses "
        "23 (sign test p = 0.00026; YCB outside test50 +50 / -20; thin development set +6 / -3): the development set "
        "supports the refinement")
    refinement = ev["planner_selection"]["comparisons"]["refinement"]
    neutral = {**ev["planner_selection"], "comparisons": {"refinement": dict(refinement, supported=False)}}
    assert results.planner_selection_sentence(neutral).endswith(
        "the development set does not separate the refinement from the argmax at this significance; it is kept as "
        "configured, with no measured benefit")
    rejected = {**ev["planner_selection"], "comparisons": {"refinement": dict(refinement, supported=False,
                                                                               rejected=True)}}
    assert results.planner_selection_sentence(rejected).endswith(
        "the development set rejects the refinement, so the configured planner is not the development set's choice")
    off = dict(ev["planner_selection"], cem_iterations=0)
    assert results.planner_selection_sentence(off).endswith(
        "supports the refinement, so the configured planner is not the development set's choice")
    og = rows["gesture choice"]
    assert og[1:3] == ["the GSNN's argmax", "every gesture planned, the one whose best action the DGQNN scores highest"]
    assert og[3] == (
        "success with the GSNN's gesture (`ours_gsnn_gesture`): YCB test50 64.0 % (n = 400) (on the "
        "same test placements ours gains 33 trials and loses 11 (sign test p < 1e-06)); on the development objects "
        "(YCB outside test50, 448; thin development set, 160 placements, the same for every "
        "method) the GSNN's gesture holds 68.1 % [64.3, 71.7] % and the gesture chosen by the DGQNN 72.8 % "
        "[68.5, 76.7] %; the gesture chosen by the DGQNN gains 40 placements and loses 12 (sign test p = 0.0001; YCB "
        "outside test50 +30 / -10; thin development set +10 / -2): the development set supports the gesture chosen "
        "by the DGQNN")
    gsnn_only = dict(ev["planner_selection"], gesture_choice="gsnn")
    assert results.planner_selection_sentence(gsnn_only, "outcome_gesture").endswith(
        "supports the gesture chosen by the DGQNN, so the configured planner is not the development set's choice")
    onp = results.planner_selection_sentence(ev["planner_selection"], "onpolicy")
    assert "the DGQNN before the on-policy rounds holds 70.0 % [66.0, 74.0] %" in onp
    assert onp.endswith("gains 35 placements and loses 30 (sign test p = 0.62; YCB outside test50 +30 / -20; thin "
                        "development set +5 / -10): the development set does not separate the on-policy rounds from "
                        "the DGQNN before the on-policy rounds at this significance; it is kept as configured, with no "
                        "measured benefit")
    with pytest.raises(ValueError, match="unknown addition"):
        results.planner_selection_sentence(ev["planner_selection"], "magic")
    section = results.deviations_section(tmp_path)
    assert section.startswith(results.DEVIATIONS_HEADING) and section.count("\n| ") == 13  # the header and 12 rows
    md = "| a | b | c | d | e | f |\n|---|---|---|---|---|---|\n\n" + section
    assert "| DGQNN loss |" in results.readme_summary(md)


def test_the_evaluation_conclusion_is_worded_from_its_numbers(monkeypatch):
    """04_evaluate's conclusion: each set's rate with RESULTS' verdict words, the baselines whose
    intervals it clears (or falls below), and the candidate study's gap, all from the numbers."""
    monkeypatch.setattr(published, "success_rates", lambda: {"unseen": 0.934, "ycb": 0.92, "thin": 1.0})
    head = {"ycb_success_rate": 0.815, "ycb_ci95": [0.774, 0.85], "ycb_trials": 400,
            "thin_success_rate": 0.35, "thin_ci95": [0.255, 0.459], "thin_trials": 80}
    methods = {"static": {"ycb": {"ci95": [0.617, 0.709]}, "thin": {"ci95": [0.02, 0.122]}},
               "ours_round0": {"ycb": {"ci95": [0.78, 0.86]}, "thin": {"ci95": [0.47, 0.65]}}}
    study = {"all": {"top1_success": 0.675, "oracle_any_executed": 0.925}}
    text = results.evaluation_conclusion(head, methods, study, 10, 20)
    assert text.startswith("### Conclusion")
    ycb = next(ln for ln in text.splitlines() if ln.startswith("* **YCB test50**"))
    assert "81.5 % [77.4, 85.0] % over 400 trials against the paper's 92.0 %: 10.5 points short" in ycb
    assert "above those of: " + results.METHOD_LABELS["static"] + "; below those of: none" in ycb
    thin = next(ln for ln in text.splitlines() if ln.startswith("* **thin**"))
    assert "below those of: " + results.METHOD_LABELS["ours_round0"] in thin
    assert "unseen" not in text.split("\n\n")[2]  # a set that was not evaluated has no line
    assert "succeeds on 67.5 % of the placements" in text and "on 92.5 %: the ranking loses most" in text
    head_in = dict(head, ycb_success_rate=0.9, ycb_ci95=[0.88, 0.93])
    assert "the paper's value lies in the interval" in results.evaluation_conclusion(head_in, methods, study, 10, 20)
    assert "The candidate study was not measured." in results.evaluation_conclusion(head, methods, {}, 10, 20)


def test_the_draw_spread_is_reported_from_its_numbers(tmp_path):
    """RESULTS' section on the candidate draws: every draw's rate, and each comparison of ours
    worded by whether it holds in every draw; no section where nothing was measured."""
    (tmp_path / "metrics").mkdir()
    spread = {"draws": 3, "methods": {
        "ours": {"thin": {"rates": [0.35, 0.40, 0.30], "n_trials": 80, "mean": 0.35, "min": 0.30, "max": 0.40,
                          "sd": 0.05}},
        "ours_round0": {"thin": {"rates": [0.55, 0.45, 0.50], "n_trials": 80, "mean": 0.50, "min": 0.45, "max": 0.55,
                                 "sd": 0.05}},
        "paper": {"thin": {"rates": [0.125, 0.5, 0.1], "n_trials": 80, "mean": 0.242, "min": 0.1, "max": 0.5,
                           "sd": 0.22}}},
        "pairs": {"thin": {"ours_round0": {"ours_above": 0, "ours_below": 3, "mean_difference": -0.15},
                           "paper": {"ours_above": 2, "ours_below": 1, "mean_difference": 0.108}}}}
    (tmp_path / "metrics" / "evaluation.json").write_text(json.dumps({"draw_spread": spread}))
    text = results.draw_spread_section(tmp_path)
    assert text.startswith(results.DRAW_SPREAD_HEADING)
    assert "| thin | " + results.METHOD_LABELS["ours"] + " | 35.0 % | 35.0, 40.0, 30.0 % | 35.0 % | 5.0 |" in text
    assert ("ours against " + results.METHOD_LABELS["ours_round0"] + ": below it in every draw (mean difference "
            "-15.0 points)") in text
    assert ("ours against " + results.METHOD_LABELS["paper"] + ": above it in 2 and below in 1 of the 3 draws "
            "(mean difference +10.8 points)") in text
    assert "On the thin objects, over 3 candidate draws of the same placements: " in text
    (tmp_path / "metrics" / "evaluation.json").write_text(json.dumps({}))
    assert results.draw_spread_section(tmp_path) == ""


DEVELOPMENT_HISTORY = re.compile(r"\bissue #?\d+|\bcommit `?[0-9a-f]{7}|\bprevious (?:hand|version|commit|run)\b|"
                                 r"\b(?:first|earlier|older) version\b|\bthis commit\b", re.IGNORECASE)
"""Phrases of development history that paper-style text does not use."""


def _report_texts(path: Path):
    """Every markdown source and every text output of an executed notebook, with the cell index."""
    nb = json.loads(path.read_text())
    for i, c in enumerate(nb["cells"]):
        if c["cell_type"] == "markdown":
            yield i, "".join(c["source"])
        for o in c.get("outputs", []):
            yield i, "".join(o.get("text", ""))
            for kind, v in o.get("data", {}).items():
                if kind.startswith("text/"):
                    yield i, "".join(v)


def test_reports_and_results_read_without_development_history():
    """RESULTS.md, the README and what the executed reports show are paper-style text: no issue
    numbers, commits or earlier versions (a re-run's code version is named as code, not as history)."""
    assert DEVELOPMENT_HISTORY.search("as in the previous version") and DEVELOPMENT_HISTORY.search("commit `0591b9f`")
    assert not DEVELOPMENT_HISTORY.search("the committed run, code `0591b9f`")
    found = [f"{p}: {m.group(0)!r}" for p in (REPO / "RESULTS.md", REPO / "README.md")
             for m in DEVELOPMENT_HISTORY.finditer(p.read_text())]
    for p in sorted((REPO / "reports").glob("*.ipynb")):
        found += [f"{p.name} cell {i}: {m.group(0)!r}" for i, t in _report_texts(p) for m in DEVELOPMENT_HISTORY.finditer(t)]
    assert not found, found


def test_compared_names_both_sides_in_the_one_wording_of_the_reports():
    assert results.compared([0.5, 0.6], [0.1, 0.2], "ours", "static") == "ours above static, intervals apart"
    assert results.compared([0.1, 0.2], [0.5, 0.6], "ours", "static") == "ours below static, intervals apart"
    assert results.compared([0.1, 0.5], [0.4, 0.6], "ours", "static") == "ours and static not separated (the intervals overlap)"
    assert results.compared([float("nan")] * 2, [0.4, 0.6], "ours", "static") == "ours and static without intervals to compare"
    # every relation separated() can answer has its words
    assert set(results.RELATION_WORDS) == {"above", "below", "not separated", "no interval"}


def test_failure_table_gives_every_method_on_every_set():
    """Each set's trials of each method: the successes plus the failure counts add up to the trials,
    the most frequent reason first, a reason a method never had counted as 0."""
    from dyngrasp.report import results

    methods = {"ours": {"unseen": {"n_trials": 10, "n_successes": 6, "failures": {"not_lifted": 3, "penetration": 1}},
                        "thin": {"n_trials": 4, "n_successes": 1, "failures": {"not_lifted": 3}}},
               "centroid": {"unseen": {"n_trials": 10, "n_successes": 5,
                                       "failures": {"dropped_during_push": 1, "not_lifted": 4}}}}
    df = results.failure_frame(methods)
    assert list(df.columns) == ["set", "method", "trials", "successes", "not_lifted", "dropped_during_push", "penetration"]
    assert len(df) == 3
    reasons = df[["not_lifted", "dropped_during_push", "penetration"]].sum(axis=1)
    assert (df["successes"] + reasons == df["trials"]).all()
    assert df.iloc[1].tolist() == ["unseen", results.METHOD_LABELS["centroid"], 10, 5, 4, 1, 0]
    table = results.failure_table(methods)
    assert table.splitlines()[0] == "| set | method | trials | successes | not lifted | dropped during push | penetration |"
    assert results.failure_table({}) == ""


def test_hand_values_show_rare_events():
    from dyngrasp.report import results

    assert results._hand_value("unstable", 1 / 14494) == "0.0069 %"
    assert results._hand_value("unstable", 0.00015) == "0.015 %"
    assert results._hand_value("unstable", 0.0) == "0.0 %"
    assert results._hand_value("tip gap [m]", 0.0399) == "4.0 cm"


def test_gesture_choice_table_and_sentence():
    """The GSNN's gesture choice beside the DGQNN's on each set: success, n, the gestures chosen with
    their success, and one comparison of the two intervals per set."""
    from dyngrasp.report import results

    def rate(k, n, by):
        return {"success_rate": k / n, "n_trials": n, "n_successes": k, "ci95": list(results.wilson_interval(k, n)),
                "by_gesture": {g: {"n_trials": t, "success_rate": s} for g, (t, s) in by.items()}}

    methods = {"ours_gsnn_gesture": {"unseen": rate(60, 100, {"power": (70, 0.6), "precision": (30, 0.6)}),
                                     "gesture_rule_agreement": {"unseen": 0.8}},
               "ours": {"unseen": rate(90, 100, {"power": (100, 0.9)}), "gesture_rule_agreement": {"unseen": 0.7}}}
    df = results.gesture_choice_frame(methods)
    assert df["n"].tolist() == [100, 100]
    assert df["power chosen (success)"].tolist() == ["70 (60.0 %)", "100 (90.0 %)"]
    assert df["medium wrap chosen (success)"].tolist() == ["0", "0"]
    assert df["= labelling rule"].tolist() == ["80.0 %", "70.0 %"]
    s = results.gesture_choice_sentence(methods)
    assert s == "On unseen, the DGQNN's choice above the GSNN's, intervals apart (90.0 % against 60.0 %, n = 100 each)."
    assert results.gesture_choice_sentence({"ours": methods["ours"]}) == ""
    assert df["method"].tolist() == ["ours with the GSNN's gesture", results.METHOD_LABELS["ours"]]
    assert results.gesture_choice_frame({}).empty


def test_data_cache_note_says_when_the_shards_came_from_the_cache():
    from dyngrasp.report import results

    made = {"grasp_worker_s": 1400.0, "gesture_worker_s": 400.0}
    assert results.data_cache_note(made | {"grasp_generation_this_run_s": 700.0,
                                           "gesture_generation_this_run_s": 200.0}, 2) == "shards generated this run"
    note = results.data_cache_note(made | {"grasp_generation_this_run_s": 0.6, "gesture_generation_this_run_s": 0.9}, 2)
    assert note == "shards from the cache (2 s this run); generating them took 15.0 min on 2 workers when computed"
    assert results.data_cache_note(None, 2) == "" and results.data_cache_note({}, 2) == ""


def test_small_p_values_print_as_below_the_metric_files_precision():
    """The metric files keep six decimals: a p-value stored as 0 prints as below 1e-6, never as 0."""
    assert results.p_text(0.0) == "p < 1e-06" and results.p_text(4e-7) == "p < 1e-06"
    assert results.p_text(1e-6) == "p = 1e-06" and results.p_text(0.0312) == "p = 0.031"
    assert results.p_text(1.0) == "p = 1"


def test_gesture_choice_is_compared_paired_by_placement():
    """The outcome-driven gesture against the GSNN's on the same placements: per set and over all,
    the trials gained and lost and the sign test, computed from the trial rows and put in words."""
    import pandas as pd

    rows = []
    for w, n, gsnn, ours in (("unseen", 4, [1, 0, 0, 1], [1, 1, 1, 0]), ("ycb", 3, [0, 0, 0], [1, 1, 0])):
        for t in range(n):
            rows += [{"method": "ours_gsnn_gesture", "test_set": w, "object": "o", "trial": t, "success": bool(gsnn[t])},
                     {"method": "ours", "test_set": w, "object": "o", "trial": t, "success": bool(ours[t])},
                     {"method": "random", "test_set": w, "object": "o", "trial": t, "success": True}]
    df = pd.DataFrame(rows)
    p = evaluation.paired_by_set(df, "ours_gsnn_gesture", "ours")
    assert list(p) == ["unseen", "ycb", "all"]
    assert (p["unseen"]["gained"], p["unseen"]["lost"]) == (2, 1) and (p["ycb"]["gained"], p["ycb"]["lost"]) == (2, 0)
    assert (p["all"]["gained"], p["all"]["lost"]) == (4, 1) and p["all"]["p_paired"] == 0.375  # binomial, 5 changed
    assert evaluation.paired_by_set(df, "ours", "paper") == {}
    assert list(evaluation.paired_by_set(df, "ours_gsnn_gesture", "ours", sets=["ycb"])) == ["ycb", "all"]
    # ours' comparison with every other method: the same pairing, from ours' side
    mine = evaluation.paired_with(df, "ours", ["ours", "ours_gsnn_gesture", "random"])
    assert list(mine) == ["ours_gsnn_gesture", "random"] and mine["ours_gsnn_gesture"] == p
    assert (mine["random"]["all"]["gained"], mine["random"]["all"]["lost"]) == (0, 2)
    rate = {"success_rate": 0.5, "ci95": [0.2, 0.8], "n_trials": 4}
    text = results.gesture_choice_sentence({"ours": {"unseen": rate}, "ours_gsnn_gesture": {"unseen": rate}}, p)
    assert "n = 4 each), and paired by placement it gains 2 trials and loses 1 (sign test p = 1)" in text
    assert text.endswith("Over every set, paired by placement, the DGQNN's choice gains 4 trials and loses 1 "
                         "(sign test p = 0.38).")
    assert results.gesture_choice_sentence({"ours": {"unseen": rate}}, p) == ""
