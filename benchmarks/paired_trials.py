"""Two evaluations of the same trials compared trial by trial: per method and test set, the
success of each, how many trials were lost and gained, and the paired sign test
(``dyngrasp.infra.metrics.paired_change``, the test the twin's tolerances use).

    python benchmarks/paired_trials.py OLD_TRIALS_CSV [NEW_TRIALS_CSV]

``NEW_TRIALS_CSV`` defaults to ``metrics/evaluation_trials.csv``; an earlier commit's file is
``git show <commit>:metrics/evaluation_trials.csv > /tmp/old.csv``. Trials are matched by test set,
object, object index and trial (placement); only trials present in both are compared. A file
written before the CEM planner became ``ours`` (it names it ``ours_cem``) is read in today's names.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from dyngrasp.infra.metrics import paired_change  # noqa: E402
from dyngrasp.review.compare import OLD_METHOD_NAMES  # noqa: E402


def current_names(trials: pd.DataFrame) -> pd.DataFrame:
    """Trials of a run that still names the CEM planner ``ours_cem`` in today's names (``ours``;
    its argmax ``ours_argmax``), so that the same planner is compared with itself."""
    if "ours_cem" not in set(trials["method"]):
        return trials
    return trials.assign(method=trials["method"].map(lambda m: OLD_METHOD_NAMES.get(m, m)))


def paired_table(old: pd.DataFrame, new: pd.DataFrame) -> pd.DataFrame:
    """One row per (method, test set): n, the two success rates, lost, gained and the sign test's p."""
    rows = []
    cols = {"trial": "placement", "success": "held"}
    for (method, test_set), a in old.groupby(["method", "test_set"]):
        b = new[(new["method"] == method) & (new["test_set"] == test_set)]
        a, b = (x.assign(object_index=x["object"] + "#" + x["object_index"].astype(str)).rename(columns=cols)
                for x in (a, b))
        both = a.merge(b[["object_index", "placement"]], on=["object_index", "placement"])
        if not len(both):
            continue
        b = b.merge(both[["object_index", "placement"]], on=["object_index", "placement"])
        rows.append({"method": method, "test_set": test_set, "n": len(both), "old": both["held"].mean(),
                     "new": b["held"].mean(), **paired_change(both, b)})
    return pd.DataFrame(rows)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("old")
    ap.add_argument("new", nargs="?", default="metrics/evaluation_trials.csv")
    a = ap.parse_args(argv)
    for f in (a.old, a.new):
        if not Path(f).is_file():
            ap.error(f"no such trials file: {f}")
    t = paired_table(current_names(pd.read_csv(a.old)), current_names(pd.read_csv(a.new)))
    print(t.to_string(index=False, float_format=lambda v: f"{v:.3f}"))


if __name__ == "__main__":
    main()
