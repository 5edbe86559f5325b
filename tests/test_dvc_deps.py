"""Each papermill stage passes the params file and paths only (its notebook reads every value from the file).
Which layer folders a stage depends on is checked by tests/test_layers.py, following every import."""
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]


_VALUE_OPTIONS = {"-y", "--parameters_yaml", "-r", "--parameters_raw", "-f", "--parameters_file", "-b",
                  "--parameters_base64"}


def _keys(node) -> set[str]:
    if not isinstance(node, dict):
        return set()
    return set(node).union(*(_keys(v) for v in node.values()))


def test_stage_cmds_pass_only_the_params_file_and_paths():
    """A notebook reads every value from params.yaml itself: a papermill stage passes
    ``-p params_file params.yaml`` and paths (a name ending in _file, _dir or _root, or a value with
    a "/"), never a params.yaml value (``${...}``), so a notebook's values cannot drift from the file."""
    import shlex

    stages = yaml.safe_load((REPO / "dvc.yaml").read_text())["stages"]
    keys = _keys(yaml.safe_load((REPO / "params.yaml").read_text()))
    notebook_stages = 0
    for name, st in stages.items():
        words = shlex.split(st["cmd"])
        # every stage runs through the recorder of its wall time and memory, named after the stage
        assert words[:5] == ["python", "-m", "dyngrasp.infra.stagerun", name, "--"], f"stage {name}: {st['cmd']}"
        assert f"timings/stages/{name}.json" in [next(iter(o)) if isinstance(o, dict) else o for o in st["outs"]]
        words = words[5:]
        if words[0] != "papermill":
            continue
        notebook_stages += 1
        assert "${" not in st["cmd"], f"stage {name}: its cmd passes a params.yaml value; the notebook reads it"
        passed, i = {}, 0
        while i < len(words):
            assert words[i] not in _VALUE_OPTIONS, f"stage {name} passes values with {words[i]}"
            if words[i] in ("-p", "--parameters"):
                passed[words[i + 1]] = words[i + 2]
                i += 3
            else:
                i += 1
        assert passed.get("params_file") == "params.yaml", f"stage {name} must pass -p params_file params.yaml"
        for k, v in passed.items():
            if k == "params_file":
                continue
            assert k not in keys, f"stage {name} passes -p {k}, a params.yaml value"
            assert k.endswith(("_file", "_dir", "_root")) or "/" in v, f"stage {name} passes -p {k} {v}: not a path"
    assert notebook_stages >= 9


def test_results_know_the_pipeline_order():
    """RESULTS.md lists the stages' run times in dvc.yaml's order, and the figures stage reads every
    other stage's record."""
    from dyngrasp.report.results import PIPELINE_ORDER

    stages = yaml.safe_load((REPO / "dvc.yaml").read_text())["stages"]
    assert tuple(stages) == PIPELINE_ORDER
    deps = stages["figures"]["deps"]
    assert all(f"timings/stages/{n}.json" in deps for n in PIPELINE_ORDER if n != "figures")
