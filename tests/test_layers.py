"""The library's layers: no import cycle, no upward import, no private name across modules (every import
followed, those inside functions too), and each dvc.yaml stage depends on the layer folders it runs."""
from pathlib import Path

import pytest
import yaml

from dyngrasp.infra import layers

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def graph():
    return layers.graph()


def test_every_module_is_in_a_layer(graph):
    modules, _ = graph
    for m in modules:
        if m != "dyngrasp":
            layers.layer_of(m)  # raises for a module outside every layer
    assert (REPO / "dyngrasp" / "__init__.py").read_text().strip() == ""  # nothing runs on `import dyngrasp`


def test_no_import_cycle(graph):
    _, edges = graph
    assert layers.cycles(edges) == []


def test_imports_go_only_downward(graph):
    _, edges = graph
    bad = [f"{e.source}:{e.line} imports {e.target} ({layers.layer_of(e.source)} < {layers.layer_of(e.target)})"
           for e in layers.upward(edges)]
    assert bad == []


def test_no_private_name_across_modules(graph):
    _, edges = graph
    assert [f"{e.source}:{e.line} takes {e.names} from {e.target}" for e in layers.private_imports(edges)] == []


def test_the_checks_can_fail(tmp_path):
    """A package with an upward import, a cycle through a function-level import and a private import."""
    pkg = tmp_path / "dyngrasp"
    for d in ("infra", "sim", "studies"):
        (pkg / d).mkdir(parents=True)
        (pkg / d / "__init__.py").write_text("")
    (pkg / "__init__.py").write_text("")
    (pkg / "sim" / "a.py").write_text("from dyngrasp.studies.b import f\n")
    (pkg / "studies" / "b.py").write_text("def f():\n    from dyngrasp.sim import a\n")
    (pkg / "infra" / "c.py").write_text("from dyngrasp.sim.a import _hidden\n")
    _, edges = layers.graph(pkg)
    assert [(e.source, e.target) for e in layers.upward(edges)] == [("dyngrasp.infra.c", "dyngrasp.sim.a"),
                                                                    ("dyngrasp.sim.a", "dyngrasp.studies.b")]
    assert layers.cycles(edges) == [["dyngrasp.sim.a", "dyngrasp.studies.b"]]
    assert [e.names for e in layers.private_imports(edges)] == [("_hidden",)]
    assert any(e.lazy for e in edges)


def test_stage_deps_are_the_layer_folders_it_runs():
    stages = yaml.safe_load((REPO / "dvc.yaml").read_text())["stages"]
    for name, st in stages.items():
        deps = st.get("deps", [])
        entry = layers.stage_entry_points(st)
        assert entry, f"stage {name} names no notebook or script among its deps"
        need = layers.stage_folders(entry)
        missing = sorted(f for f in need if not any(f == d.rstrip("/") or f.startswith(d.rstrip("/") + "/")
                                                      for d in deps))
        assert not missing, f"stage {name} runs {missing} but does not depend on them"
        stale = [d for d in deps if d.startswith("dyngrasp/") and not (REPO / d).exists()]
        assert not stale, f"stage {name} depends on paths that do not exist: {stale}"
        extra = sorted(d.rstrip("/") for d in deps if d.startswith("dyngrasp/") and d.rstrip("/") not in need
                       and not d.endswith(".yaml"))
        assert not extra, f"stage {name} depends on {extra}, which it never imports"


def test_stage_entry_points_are_what_the_command_runs():
    st = {"cmd": "papermill notebooks/06_figures.ipynb reports/06_figures.ipynb -p params_file params.yaml",
          "deps": ["notebooks/06_figures.ipynb", "reports/00b_hand.ipynb", "benchmarks/planner.py", "dyngrasp/sim"]}
    assert [p.relative_to(layers.REPO_ROOT).as_posix() for p in layers.stage_entry_points(st)] == [
        "notebooks/06_figures.ipynb"]  # a report it reads is data, a script it does not run is not code
