"""The re-run checker (dyngrasp.review.compare): the committed run against itself is all the same, a
perturbed copy fails, the published re-run on another machine is within noise, every RESULTS.md
metric is compared."""
import json
import shutil
from pathlib import Path

import pytest

from dyngrasp.report import results
from dyngrasp.review import compare

REPO = Path(__file__).resolve().parents[1]
RERUN = REPO / "reruns" / "amd-epyc-2026-12-17"


def _copy_run(dst: Path) -> Path:
    for d in ("metrics", "timings"):
        shutil.copytree(REPO / d, dst / d)
    shutil.copy(REPO / "dvc.lock", dst / "dvc.lock")
    return dst


def test_the_committed_run_against_itself_is_the_same():
    out = compare.compare(compare.Run(REPO), compare.Run(REPO))
    verdicts = {o.verdict for o in out}
    assert verdicts <= {compare.SAME, compare.MISSING}, [o.claim.label for o in out if o.verdict not in verdicts]
    assert sum(o.verdict == compare.SAME for o in out) >= 100
    assert compare.main([str(REPO)]) == 0


def _perturb(path: Path, key: str, value):
    data = json.loads(path.read_text())
    node = data
    *parents, last = key.split(".")
    for p in parents:
        node = node[p]
    node[last] = value
    path.write_text(json.dumps(data))


def test_a_perturbed_copy_fails(tmp_path, capsys):
    run = _copy_run(tmp_path / "run")
    ev = json.loads((REPO / "metrics" / "evaluation.json").read_text())
    rate = ev["methods"]["ours"]["ycb"]["success_rate"]
    _perturb(run / "metrics" / "evaluation.json", "methods.ours.ycb.success_rate", rate - 0.25)  # 100 of 400 trials
    out = {o.claim.label: o for o in compare.compare(compare.Run(REPO), compare.Run(run))}
    assert out["success, ours, ycb"].verdict == compare.DIFFERENT
    assert out["success, ours, unseen"].verdict == compare.SAME
    assert compare.main([str(run)]) == 1
    assert "| success, ours, ycb |" in capsys.readouterr().out


def test_a_changed_configuration_is_different_not_noise(tmp_path):
    run = _copy_run(tmp_path / "run")
    _perturb(run / "metrics" / "data.json", "grasp_params_hash", "0000000000000000")
    out = {o.claim.label: o for o in compare.compare(compare.Run(REPO), compare.Run(run))}
    assert out["data: grasp_params_hash"].verdict == compare.DIFFERENT
    assert compare.main([str(run)]) == 1


def test_a_small_shift_is_within_noise(tmp_path):
    run = _copy_run(tmp_path / "run")
    ev = json.loads((REPO / "metrics" / "evaluation.json").read_text())
    rate = ev["methods"]["ours"]["ycb"]["success_rate"]
    _perturb(run / "metrics" / "evaluation.json", "methods.ours.ycb.success_rate", rate - 4 / 400)
    out = {o.claim.label: o for o in compare.compare(compare.Run(REPO), compare.Run(run))}
    assert out["success, ours, ycb"].verdict == compare.NOISE
    assert 0.05 < out["success, ours, ycb"].p <= 1


def test_holm_keeps_the_family_wise_level():
    c = compare.Claim("x", "f", "k", "rate")
    outs = [compare.Outcome(c, 0, 1, 1.0, p, compare.NOISE) for p in (0.001, 0.012, 0.04, 0.5)]
    compare.holm(outs, 0.05)
    # 0.001 < 0.05/4 and 0.012 < 0.05/3 reject; 0.04 >= 0.05/2 stops the step-down
    assert [o.verdict for o in outs] == [compare.DIFFERENT, compare.DIFFERENT, compare.NOISE, compare.NOISE]


def test_the_published_rerun_on_another_machine_is_within_noise():
    """Intel Xeon (committed) against AMD EPYC (re-run), the same commit: the exact items agree and
    no statistical claim is different; the machine and the unchanged code are named."""
    base, other = compare.Run(RERUN / "committed"), compare.Run(RERUN / "rerun")
    out = compare.compare(base, other)
    assert [o.claim.label for o in out if o.verdict == compare.DIFFERENT] == []
    assert all(o.verdict in (compare.SAME, compare.MISSING) for o in out if o.claim.kind == "exact")
    assert sum(o.verdict == compare.NOISE for o in out) >= 30  # the machine does move the numbers
    ctx = compare.context(base, other)
    assert "Intel" in ctx[0] and "AMD EPYC" in ctx[0]
    assert ctx[1] == "code: the same in every stage" and ctx[2] == "parameters: the same in every stage"
    rows = compare.method_comparisons(base, other)
    flipped = {(r["method"], r["set"]) for r in rows if not r["same_sign"]}
    # ours (read in today's names: the CEM planner, then ours_cem) against its argmax on unseen objects flips
    assert ("ours_argmax", "unseen") in flipped


def test_other_code_is_named(tmp_path):
    run = _copy_run(tmp_path / "run")
    lock = (run / "dvc.lock").read_text()
    entry = "path: dyngrasp/sim/hand.py\n      hash: md5\n      md5: "  # a library file a stage runs
    assert entry in lock
    (run / "dvc.lock").write_text(lock.replace(entry, entry + "0", 1))
    ctx = compare.context(compare.Run(REPO), compare.Run(run))
    assert ctx[1].startswith("code: differs in stages")


def test_bad_input_exits_2(tmp_path, capsys):
    assert compare.main([str(tmp_path / "nowhere")]) == 2
    assert "no metrics/ folder" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        compare.main([str(REPO), "--alpha", "2"])


def test_every_results_metric_is_compared():
    """Each metric key a RESULTS.md row cites is a compared claim (or the same number under the
    key the checker compares)."""
    alias = {("metrics/evaluation.json", f"{s}_success_rate"): f"methods.ours.{s}.success_rate"
             for s in ("unseen", "ycb", "thin")}
    alias |= {("metrics/evaluation.json", f"paper_headline.{s}_success_rate"): f"methods.paper.{s}.success_rate"
              for s in ("unseen", "ycb", "thin")}
    compared = {(c.file, c.key) for c in compare.claims(compare.Run(REPO), compare.Run(REPO))}
    missing = []
    for r in results.rows(REPO):
        for src in filter(None, r.source.split("; ")):
            f, _, k = src.partition(": ")
            if f.startswith("metrics/") and (f, alias.get((f, k), k)) not in compared:
                missing.append(src)
    assert missing == []


def test_a_run_from_before_the_refined_planner_is_read_in_todays_method_names():
    """A run whose evaluation still names the CEM planner ``ours_cem`` (and the argmax ``ours``) is
    compared in today's names: its CEM planner as ``ours``, its argmax as ``ours_argmax``, the top-level
    headline that of the CEM planner; a run in today's names is left as it is."""
    old = {"methods": {"ours": {"ycb": {"success_rate": 0.7}}, "ours_cem": {"ycb": {"success_rate": 0.8}},
                       "static": {"ycb": {"success_rate": 0.6}}},
           "ycb_success_rate": 0.7, "ycb_trials": 400, "ours_cem_headline": {"ycb_success_rate": 0.8, "ycb_trials": 400},
           "static_headline": {"ycb_success_rate": 0.6}, "candidate_study": {"all": {}}}
    new = compare.current_vocabulary(old)
    assert new["methods"]["ours"]["ycb"]["success_rate"] == 0.8 == new["ycb_success_rate"]
    assert new["methods"]["ours_argmax"]["ycb"]["success_rate"] == 0.7 == new["ours_argmax_headline"]["ycb_success_rate"]
    assert "ours_cem" not in new["methods"] and "ours_cem_headline" not in new
    assert new["static_headline"] == old["static_headline"] and new["candidate_study"] == old["candidate_study"]
    today = {"methods": {"ours": {}, "ours_argmax": {}}, "ycb_success_rate": 0.8}
    assert compare.current_vocabulary(today) is today and compare.current_vocabulary(None) is None
    rerun = compare.Run(REPO / "reruns" / "amd-epyc-2026-12-17" / "rerun")
    assert "ours_argmax" in rerun.get("metrics/evaluation.json", "methods")
