"""Re-checking a run: another run's ``metrics/`` against the committed ones, claim by claim.

Results are bitwise reproducible on the same CPU model with the same ``environment.lock`` and
statistically equivalent elsewhere (:mod:`dyngrasp.infra.provenance`). This module says which of
the two a re-run shows. Every claim of ``RESULTS.md`` that a metric file holds is compared, with
the baselines on every test set:

* **exact** items (configuration hashes, dataset and network sizes, Table 1's geometry, the
  analytic Q1 case, trial counts) must be equal;
* **rates** (successes of n trials) by Fisher's exact two-sided test;
* **means** with a 95 % interval (Q1) by the normal approximation of their difference, and ROC AUC
  by the Hanley-McNeil standard error;
* **reported** items without a sampling model (the Figure 4E best cell, a maximum over noisy cells;
  the prism's Q1 over its few held grasps; the MJWarp benchmark) are shown, *same* or *not judged*.

A statistical claim is *same* when the values are equal, *within noise* when the difference is
not significant, *different* when it is: Holm's step-down correction over all statistical claims
keeps the chance of calling any of them different by noise alone under ``alpha``. Timings are
machine-dependent and are never compared. The report also names where the runs' machines and
libraries differ (their timing files' provenance) and where ``dvc.lock`` shows other code or
parameters, in which case a difference need not come from the machine.

``python -m dyngrasp.review.compare RUN [--base DIR | --base-rev REV]`` (``make check RUN=...``)
prints the table and exits 1 if any claim is different, 2 on bad input.
"""
from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import yaml
from scipy import stats

from dyngrasp.infra import provenance
from dyngrasp.infra.metrics import wilson_interval
from dyngrasp.infra.paths import REPO_ROOT
from dyngrasp.report import results

SAME, NOISE, DIFFERENT, MISSING = "same", "within noise", "different", "not in both runs"
NOT_JUDGED = "not judged"  # shown, without a test: a maximum over noisy cells, a mean of a handful of grasps
SETS = ("unseen", "ycb", "thin", "overall")
ALPHA = 0.05
PROVENANCE_RECORDS = ("timings/stages/generate_data.json", "timings/data.json")
"""Where a run's machine is read from: the first of these that names it."""
CODE_PREFIXES = ("dyngrasp", "notebooks", "assets", "benchmarks")


EVALUATION = "metrics/evaluation.json"
OLD_METHOD_NAMES = {"ours": "ours_argmax", "ours_cem": "ours"}
"""A run made before the refined planner became ``ours`` names it ``ours_cem`` and the argmax ``ours``."""


def current_vocabulary(ev: dict | None) -> dict | None:
    """An evaluation's metrics in today's method names: a run that still has ``ours_cem`` (the CEM
    planner, now ``ours``) has its methods, their ``<method>_headline`` blocks and its top-level
    headline (then the argmax planner's) renamed, so that every claim compares like with like."""
    if not ev or "ours_cem" not in (ev.get("methods") or {}):
        return ev
    out = {k: v for k, v in ev.items() if not k.endswith("_headline")}
    out["methods"] = {OLD_METHOD_NAMES.get(m, m): v for m, v in ev["methods"].items()}
    top = {k: v for k, v in ev.items() if k.startswith(tuple(f"{w}_" for w in ("unseen", "ycb", "thin")))}
    for k in top:
        del out[k]
    out.update(ev.get("ours_cem_headline") or {})
    out["ours_argmax_headline"] = top
    for k, v in ev.items():
        if k.endswith("_headline") and k != "ours_cem_headline":
            out[k] = v
    return out


class Run:
    """The files of one run: a directory, or a git revision of this repository (``rev``)."""

    def __init__(self, root: str | Path | None = None, rev: str | None = None, repo: Path = REPO_ROOT):
        if (root is None) == (rev is None):
            raise ValueError("a run is a directory or a git revision, exactly one of them")
        self.root, self.rev, self.repo = (Path(root) if root is not None else None), rev, repo
        if self.root is not None and not (self.root / "metrics").is_dir():
            raise FileNotFoundError(f"{self.root} has no metrics/ folder: not the output of a run")
        if self.rev is not None and self._git_text("metrics") is None:
            raise FileNotFoundError(f"git revision {rev!r} has no metrics/ folder in {repo}")
        self.name = str(self.root) if self.root is not None else f"git {rev}"
        self._json: dict[str, dict | None] = {}

    def _git_text(self, rel: str) -> str | None:
        r = subprocess.run(["git", "-C", str(self.repo), "show", f"{self.rev}:{rel}"],
                           capture_output=True, text=True)
        return r.stdout if r.returncode == 0 else None

    def text(self, rel: str) -> str | None:
        if self.root is not None:
            p = self.root / rel
            return p.read_text() if p.is_file() else None
        return self._git_text(rel)

    def json(self, rel: str) -> dict | None:
        if rel not in self._json:
            t = self.text(rel)
            d = json.loads(t) if t is not None else None
            self._json[rel] = current_vocabulary(d) if rel == EVALUATION else d
        return self._json[rel]

    def get(self, rel: str, key: str):
        return results.lookup(self.json(rel), key)

    def machine(self) -> tuple[dict | None, str | None]:
        """(provenance record, CPU line) of the run's machine, from its timing files."""
        for rel in PROVENANCE_RECORDS:
            d = self.json(rel)
            if d and (d.get("provenance") or d.get("cpu")):
                return d.get("provenance"), d.get("cpu")
        return None, None


@dataclass(frozen=True)
class Claim:
    """One compared quantity. ``kind``: exact, rate, mean, auc or reported. ``n`` is a trial count (rates),
    ``ci`` the 95 % interval (means), ``pos_neg`` the positives and negatives (AUC)."""
    label: str
    file: str
    key: str
    kind: str
    n: str | int | None = None  # a key of the same file, or a number
    ci: str | None = None
    pos_neg: tuple[str, str] | None = None  # keys: positive rate, n


@dataclass
class Outcome:
    claim: Claim
    base: object
    other: object
    diff: float | None
    p: float | None
    verdict: str
    n: tuple | None = None  # (committed, re-run) trials of a rate


def _n(run: Run, c: Claim):
    return c.n if isinstance(c.n, int) else run.get(c.file, c.n) if c.n else None


def claims(base: Run, other: Run) -> list[Claim]:
    """Every compared claim: RESULTS.md's rows, the baselines on every set, the exact items."""
    out: list[Claim] = []
    ev = "metrics/evaluation.json"
    methods = sorted(set(base.get(ev, "methods") or {}) & set(other.get(ev, "methods") or {}))
    for m in methods:
        for s in SETS:
            out.append(Claim(f"success, {m}, {s}", ev, f"methods.{m}.{s}.success_rate", "rate",
                             n=f"methods.{m}.{s}.n_trials"))
            if s != "overall":
                out.append(Claim(f"Q1 after the lift, {m}, {s}", ev, f"methods.{m}.{s}.q1_after_lift_mean", "mean",
                                 ci=f"methods.{m}.{s}.q1_after_lift_ci95"))
            out.append(Claim(f"trials, {m}, {s}", ev, f"methods.{m}.{s}.n_trials", "exact"))
    for s in ("unseen", "ycb", "thin"):
        out.append(Claim(f"gesture agrees with the rule, {s}", ev, f"gesture_rule_agreement.{s}", "rate",
                         n=f"methods.ours.{s}.n_trials"))
    for s in ("all", "unseen", "ycb", "thin"):
        for k, lab in (("top1_success", "first choice succeeds"), ("oracle_any_executed", "some executed candidate succeeds")):
            out.append(Claim(f"candidate study: {lab}, {s}", ev, f"candidate_study.{s}.{k}", "rate",
                             n=f"candidate_study.{s}.placements"))
    q = "metrics/q1.json"
    for s in ("unseen", "ycb", "thin"):
        for k, lab in (("q1_ours", "ours, executed"), ("q1_static", "static, planned"),
                       ("q1_static_executed", "static, executed")):
            out.append(Claim(f"Q1 {lab}, {s}", q, f"{s}_{k}_mean", "mean", ci=f"{s}_{k}_ci95"))
    for k, lab in (("prism_ours_success_rate", "prism held by ours"), ("prism_static_success_rate", "prism held by static")):
        out.append(Claim(lab, q, k, "rate", n="prism_trials"))
    out += [Claim("prism: Q1 of the held dynamic grasps", q, "prism_ours_q1_after_lift_mean_successful", "reported"),
            Claim("prism: held grasps touching the resting face", q,
                  "prism_ours_resting_face_contact_fraction_successful", "reported")]
    out += [Claim("prism: first force-closure mu, analytic", q, "inclined_faces_first_force_closure_mu", "exact"),
            Claim("prism: first force-closure mu, static planner", q, "static_prism_first_force_closure_mu", "exact"),
            Claim("tan 30 deg", q, "tan30", "exact"), Claim("Q1 trials", q, "n_trials", "exact"),
            Claim("prism trials", q, "prism_trials", "exact")]
    d = "metrics/data.json"
    out += [Claim("grasp success in the data", d, "success_fraction", "rate", n="n_grasps"),
            Claim("grasps lifted in the data", d, "lifted_fraction", "rate", n="n_grasps"),
            Claim("card trials succeed", d, "card_success_fraction", "rate", n="card_trials")]
    for k in ("grasp_params_hash", "gesture_params_hash", "n_grasps", "n_gesture_images", "n_grasp_objects",
              "card_trials", "heatmap_trials", "heatmap_step_m"):
        out.append(Claim(f"data: {k}", d, k, "exact"))
    out.append(Claim("Figure 4E best cell [cm]", d, "heatmap_best_cell_cm", "reported"))
    g = "metrics/gsnn.json"
    out += [Claim("GSNN test accuracy", g, "test_accuracy", "rate", n="n_test")]
    out += [Claim(f"GSNN: {k}", g, k, "exact") for k in ("n_parameters", "n_test", "n_train", "n_val", "epochs")]
    q2 = "metrics/dgqnn.json"
    out += [Claim("DGQNN test accuracy", q2, "test_accuracy", "rate", n="n_test"),
            Claim("DGQNN test ROC AUC", q2, "roc_auc", "auc", pos_neg=("positive_rate", "n_test"))]
    out += [Claim(f"DGQNN: {k}", q2, k, "exact") for k in ("n_parameters", "members", "n_test", "n_train_uniform",
                                                           "n_train_onpolicy", "epochs")]
    t = "metrics/hardware_twin.json"
    out += [Claim("twin: held", t, "success_rate", "rate", n="n_trials"), Claim("twin: trials", t, "n_trials", "exact")]
    gq = "metrics/gpu_equivalence.json"
    out += [Claim(f"MJWarp vs CPU: {k}", gq, k, "reported") for k in ("success_agreement", "q_correlation")]
    w = "metrics/world.json"
    out += [Claim(f"world: {k}", w, k, "exact") for k in ("n_actuators", "n_arm_actuators", "model")]
    h = "metrics/hand.json"
    for a in base.get(h, "acceptance") or []:
        measure = a["measure"]
        other_row = next((r for r in other.get(h, "acceptance") or [] if r.get("measure") == measure), None)
        if other_row is None:
            continue
        geometric = measure.endswith("[m]")
        out.append(Claim(f"hand: {measure}", h, f"acceptance[{measure}]", "exact" if geometric else "rate",
                         n=None if geometric else f"acceptance[{measure}].n"))
    for k in ("aperture_m", "thumb_behind_center_m", "grasp_center_m", "reach_span_m"):
        out.append(Claim(f"hand geometry: {k}", h, k, "exact"))
    return out


def _value(run: Run, c: Claim, key: str | None = None):
    key = key or c.key
    if c.file == "metrics/hand.json" and key.startswith("acceptance["):
        measure, _, field = key[len("acceptance["):].partition("]")
        row = next((r for r in run.get(c.file, "acceptance") or [] if r.get("measure") == measure), None)
        return None if row is None else row.get(field.lstrip(".") or "value")
    return run.get(c.file, key)


def _rate_p(p1: float, n1: int, p2: float, n2: int) -> float:
    a, b = round(p1 * n1), round(p2 * n2)
    return float(stats.fisher_exact([[a, n1 - a], [b, n2 - b]])[1])


def _z_p(diff: float, se: float) -> float:
    if se <= 0:
        return 0.0 if diff else 1.0
    return float(2 * stats.norm.sf(abs(diff) / se))


def _auc_se(auc: float, n_pos: float, n_neg: float) -> float:
    """Hanley & McNeil (1982): the standard error of an ROC AUC from its positives and negatives."""
    q1, q2 = auc / (2 - auc), 2 * auc * auc / (1 + auc)
    var = (auc * (1 - auc) + (n_pos - 1) * (q1 - auc * auc) + (n_neg - 1) * (q2 - auc * auc)) / (n_pos * n_neg)
    return math.sqrt(max(var, 0.0))


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def judge(c: Claim, base: Run, other: Run) -> Outcome:
    a, b = _value(base, c), _value(other, c)
    if a is None or b is None:
        return Outcome(c, a, b, None, None, MISSING)
    if c.kind == "reported":
        return Outcome(c, a, b, float(b) - float(a) if _finite(a) and _finite(b) else None, None,
                       SAME if a == b else NOT_JUDGED)
    if c.kind == "exact" or not (_finite(a) and _finite(b)):
        return Outcome(c, a, b, None, None, SAME if a == b else DIFFERENT)
    diff = float(b) - float(a)
    if a == b:
        n = (_n(base, c), _n(other, c)) if c.kind == "rate" and c.file != "metrics/hand.json" else None
        return Outcome(c, a, b, 0.0, 1.0, SAME, n)
    if c.kind == "rate":
        na, nb = _value(base, c, c.n) if c.file == "metrics/hand.json" else _n(base, c), \
            _value(other, c, c.n) if c.file == "metrics/hand.json" else _n(other, c)
        if not (isinstance(na, int) and isinstance(nb, int) and na > 0 and nb > 0):
            return Outcome(c, a, b, diff, None, MISSING)
        return Outcome(c, a, b, diff, _rate_p(float(a), na, float(b), nb), NOISE, (na, nb))
    if c.kind == "mean":
        ca, cb = base.get(c.file, c.ci), other.get(c.file, c.ci)
        if not (ca and cb and all(_finite(x) for x in (*ca, *cb))):
            return Outcome(c, a, b, diff, None, MISSING)
        se = math.hypot((ca[1] - ca[0]) / (2 * 1.959964), (cb[1] - cb[0]) / (2 * 1.959964))
        return Outcome(c, a, b, diff, _z_p(diff, se), NOISE)
    if c.kind == "auc":
        ses = []
        for run, v in ((base, a), (other, b)):
            rate, n = run.get(c.file, c.pos_neg[0]), run.get(c.file, c.pos_neg[1])
            if not (_finite(rate) and isinstance(n, int)):
                return Outcome(c, a, b, diff, None, MISSING)
            ses.append(_auc_se(float(v), rate * n, (1 - rate) * n))
        return Outcome(c, a, b, diff, _z_p(diff, math.hypot(*ses)), NOISE)
    raise ValueError(f"claim {c.label!r}: unknown kind {c.kind!r}")


def holm(outcomes: list[Outcome], alpha: float = ALPHA) -> None:
    """Holm's step-down correction: mark as different the statistical claims whose p-values
    reject at family-wise level ``alpha`` (in place)."""
    tested = sorted((o for o in outcomes if o.verdict == NOISE and o.p is not None), key=lambda o: o.p)
    m = len(tested)
    for i, o in enumerate(tested):
        if o.p < alpha / (m - i):
            o.verdict = DIFFERENT
        else:
            break


def _stage_code(lock: dict | None) -> dict[str, dict[str, str]]:
    out: dict[str, dict[str, str]] = {}
    for name, st in ((lock or {}).get("stages") or {}).items():
        out[name] = {d["path"]: d.get("md5", "") for d in st.get("deps", [])
                     if d["path"].split("/")[0] in CODE_PREFIXES}
    return out


def _stage_params(lock: dict | None) -> dict[str, dict]:
    return {name: st.get("params", {}) for name, st in ((lock or {}).get("stages") or {}).items()}


def context(base: Run, other: Run) -> list[str]:
    """Where the two runs differ in what produced them: the machine and libraries (provenance),
    the code and the parameters of each stage (``dvc.lock``)."""
    lines = []
    pa, ca = base.machine()
    pb, cb = other.machine()
    if pa and pb:
        diffs = provenance.differences(pa, pb)
        lines.append("machine and libraries: " + ("the same" if not diffs else "; ".join(diffs)))
    else:
        lines.append(f"machine: {ca or 'not recorded'} -> {cb or 'not recorded'}"
                     + (" (the same CPU line; the full provenance is not recorded by both)" if ca == cb else ""))
    la, lb = (yaml.safe_load(t) if (t := r.text("dvc.lock")) else None for r in (base, other))
    if la is None or lb is None:
        lines.append("code and parameters: dvc.lock missing in " + ("both runs" if la is lb else
                                                                    "the committed run" if la is None else "the re-run"))
        return lines
    code_a, code_b = _stage_code(la), _stage_code(lb)
    params_a, params_b = _stage_params(la), _stage_params(lb)
    code = sorted(s for s in set(code_a) & set(code_b) if code_a[s] != code_b[s])
    params = sorted(s for s in set(params_a) & set(params_b) if params_a[s] != params_b[s])
    lines.append("code: " + ("the same in every stage" if not code else
                             f"differs in stages {', '.join(code)}: a difference there need not come from the machine"))
    lines.append("parameters: " + ("the same in every stage" if not params else f"differ in stages {', '.join(params)}"))
    return lines


def compare(base: Run, other: Run, alpha: float = ALPHA) -> list[Outcome]:
    outcomes = [judge(c, base, other) for c in claims(base, other)]
    holm(outcomes, alpha)
    return outcomes


def _show(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, (dict, list)):
        t = json.dumps(v, sort_keys=True)
        return t if len(t) <= 40 else t[:37] + "..."
    return "-" if v is None else str(v)


def report(base: Run, other: Run, outcomes: list[Outcome], alpha: float = ALPHA) -> str:
    c = counts(outcomes)
    lines = [f"# Re-run check: {other.name} against {base.name}", ""]
    lines += [f"* {ln}" for ln in context(base, other)]
    lines += ["", f"{len(outcomes)} claims: {c[SAME]} same, {c[NOISE]} within noise, {c[DIFFERENT]} different, "
              f"{c[NOT_JUDGED]} not judged, {c[MISSING]} not in both runs (Holm-corrected at family-wise "
              f"alpha = {alpha:g}).", "",
              "| claim | committed | re-run | difference | p | verdict |", "|---|---|---|---|---|---|"]
    for o in outcomes:
        lines.append(f"| {o.claim.label} | {_show(o.base)} | {_show(o.other)} | "
                     f"{'' if o.diff is None else f'{o.diff:+.4g}'} | {'' if o.p is None else f'{o.p:.3g}'} | {o.verdict} |")
    return "\n".join(lines) + "\n"


HEADLINE = ("success, paper, unseen", "success, paper, ycb", "success, paper, thin",
            "success, ours, unseen", "success, ours, ycb", "success, ours, thin", "success, ours_argmax, unseen",
            "success, ours_argmax, ycb", "success, ours_argmax, thin", "success, centroid, unseen", "success, centroid, ycb",
            "success, centroid, thin", "success, static, unseen", "success, static, ycb", "success, static, thin",
            "GSNN test accuracy", "DGQNN test ROC AUC", "twin: held", "prism held by ours")
"""The claims whose machine-to-machine shift RESULTS.md states."""


RUN_NAMES = ("committed run", "re-run")
"""The two runs' column names: this checkout's outputs and the run it is checked against."""


def spread_markdown(outcomes: list[Outcome], names: tuple[str, str] = RUN_NAMES) -> str:
    """The headline claims of two runs on different machines: each value, the shift and verdict
    (``names``: the two runs' columns)."""
    by = {o.claim.label: o for o in outcomes}
    lines = [f"| claim | n | {names[0]} | {names[1]} | shift | verdict |", "|---|---|---|---|---|---|"]
    for label in HEADLINE:
        o = by.get(label)
        if o is None or o.verdict == MISSING:
            continue
        pct = o.claim.kind == "rate"
        show = (lambda v: f"{100 * v:.1f} %") if pct else (lambda v: f"{v:.3f}")
        shift = "" if o.diff is None else (f"{100 * o.diff:+.1f} points" if pct else f"{o.diff:+.3f}")
        n = "" if not o.n else str(o.n[0]) if o.n[0] == o.n[1] else f"{o.n[0]} / {o.n[1]}"
        lines.append(f"| {label} | {n} | {show(o.base)} | {show(o.other)} | {shift} | {o.verdict} |")
    return "\n".join(lines) + "\n"


def method_comparisons(base: Run, other: Run, ours: str = "ours") -> list[dict]:
    """``ours`` against every other method on every set, in both runs: the sign of the difference
    and whether the Wilson intervals are apart. A comparison *survives the machine* when both runs
    order the two methods the same way with intervals apart."""
    ev = "metrics/evaluation.json"
    rows = []
    methods = sorted(set(base.get(ev, "methods") or {}) & set(other.get(ev, "methods") or {}) - {ours})
    for m in methods:
        for s in ("unseen", "ycb", "thin"):
            cells = {}
            for tag, run in (("committed", base), ("rerun", other)):
                a, b = run.get(ev, f"methods.{ours}.{s}.success_rate"), run.get(ev, f"methods.{m}.{s}.success_rate")
                na, nb = run.get(ev, f"methods.{ours}.{s}.n_trials"), run.get(ev, f"methods.{m}.{s}.n_trials")
                if not all(_finite(x) for x in (a, b)) or not (na and nb):
                    break
                (la, ha), (lb, hb) = wilson_interval(round(a * na), na), wilson_interval(round(b * nb), nb)
                cells[tag] = (a - b, la > hb or ha < lb)
            if len(cells) < 2:
                continue
            (d1, apart1), (d2, apart2) = cells["committed"], cells["rerun"]
            rows.append({"set": s, "method": m, "committed_diff": d1, "rerun_diff": d2,
                         "same_sign": (d1 > 0) == (d2 > 0) and d1 != 0 and d2 != 0,
                         "survives": (d1 > 0) == (d2 > 0) and apart1 and apart2})
    return rows


def comparisons_markdown(rows: list[dict], ours: str = "ours", names: tuple[str, str] = RUN_NAMES) -> str:
    """:func:`method_comparisons` as a table (``names``: the two runs' columns)."""
    lines = [f"| set | {ours} minus | {names[0]} | {names[1]} | verdict |", "|---|---|---|---|---|"]
    for r in rows:
        verdict = ("survives the machine: the same order, intervals apart in both runs" if r["survives"] else
                   "the same order in both runs, intervals not apart in both" if r["same_sign"] else
                   "the order flips between the machines")
        lines.append(f"| {r['set']} | {r['method']} | {100 * r['committed_diff']:+.1f} points | "
                     f"{100 * r['rerun_diff']:+.1f} points | {verdict} |")
    return "\n".join(lines) + "\n"


def counts(outcomes: list[Outcome]) -> dict[str, int]:
    return {v: sum(o.verdict == v for o in outcomes) for v in (SAME, NOISE, DIFFERENT, NOT_JUDGED, MISSING)}


def spread_section(folder: str | Path, alpha: float = ALPHA) -> str:
    """RESULTS.md's section on the machine-to-machine spread, from a published re-run ``folder``
    (``committed/`` and ``rerun/``: the metric, timing and lock files of one commit run on two
    machines; ``record.json``: that commit). Every sentence is generated from the comparison."""
    folder = Path(folder)
    record = json.loads((folder / "record.json").read_text())
    base, other = Run(folder / "committed"), Run(folder / "rerun")
    out = compare(base, other, alpha)
    c = counts(out)
    head = [o for o in out if o.claim.label in HEADLINE and o.claim.kind == "rate" and o.diff is not None]
    biggest = max(head, key=lambda o: abs(o.diff)) if head else None
    rows = method_comparisons(base, other)
    survive = [f"{r['method']} on {r['set']}" for r in rows if r["survives"]]
    flip = [f"{r['method']} on {r['set']}" for r in rows if not r["same_sign"]]
    ctx = context(base, other)
    try:
        shown = folder.resolve().relative_to(REPO_ROOT).as_posix()
    except ValueError:
        shown = folder.as_posix()
    names = ("first machine", "second machine")
    text = ["", "## Across machines: the measured spread", "",
            f"One configuration of the pipeline (code `{record['commit'][:7]}`; its hand and parameters are not those "
            f"of the results above, so its numbers are not theirs) was run from scratch on two machines "
            f"({'; '.join(ctx)}; `{shown}`: `committed/` holds the first machine's outputs, `rerun/` the second's, "
            f"the files unedited). The two runs compare "
            f"as follows: of {len(out)} claims, {c[SAME]} are the same, {c[NOISE]} within noise and {c[DIFFERENT]} "
            f"different (Holm-corrected, family-wise alpha = {alpha:g}), {c[NOT_JUDGED]} shown without a test, "
            f"{c[MISSING]} not in both runs "
            f"(`make check-rerun`). " + (f"The largest headline shift is {biggest.claim.label}: "
                                         f"{100 * biggest.diff:+.1f} points (n = {biggest.n[0]}). " if biggest else "")
            + "Its spread between the machines is the measure of machine-to-machine noise used here; a re-run of "
            "the results above on another machine is judged by `make check RUN=<folder>`.", "",
            spread_markdown(out, names), "",
            "Comparisons between methods, in both runs (95 % Wilson intervals). A comparison between methods is "
            "claimed only where it survives the machine: "
            + (", ".join(survive) if survive else "none") + "; the order flips between the machines for "
            + (", ".join(flip) if flip else "none") + ".", "", comparisons_markdown(rows, names=names)]
    return "\n".join(text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m dyngrasp.review.compare", description=__doc__.split("\n\n")[0])
    ap.add_argument("run", help="the re-run: a folder with its metrics/, timings/ and dvc.lock")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--base", help="the committed run's folder (default: this checkout)")
    g.add_argument("--base-rev", help="a git revision of this repository whose committed outputs are the base")
    ap.add_argument("--alpha", type=float, default=ALPHA, help="family-wise significance level (default 0.05)")
    ap.add_argument("--out", help="also write the report (Markdown) here")
    args = ap.parse_args(argv)
    if not 0 < args.alpha < 1:
        ap.error(f"--alpha must lie in (0, 1), got {args.alpha}")
    try:
        base = Run(rev=args.base_rev) if args.base_rev else Run(args.base or REPO_ROOT)
        other = Run(args.run)
    except (FileNotFoundError, ValueError) as e:
        print(f"compare: {e}", file=sys.stderr)
        return 2
    outcomes = compare(base, other, args.alpha)
    text = report(base, other, outcomes, args.alpha)
    print(text)
    if args.out:
        Path(args.out).write_text(text)
    return 1 if any(o.verdict == DIFFERENT for o in outcomes) else 0


if __name__ == "__main__":
    sys.exit(main())
