"""The library's layers: no import cycle, no upward import, no private name across modules (every import
followed, those inside functions too), and each dvc.yaml stage depends on exactly the library files it runs."""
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


def test_stage_deps_are_exactly_the_library_files_it_runs():
    """A stage lists every library file its notebook, script or ``python -m`` command reaches, and no
    other (a change re-runs exactly the stages that run it)."""
    stages = yaml.safe_load((REPO / "dvc.yaml").read_text())["stages"]
    want = layers.stage_deps()
    for name, st in stages.items():
        assert layers.stage_entry_points(st), f"stage {name} names no notebook or script among its deps"
        have = sorted(d for d in st.get("deps", []) if d.startswith("dyngrasp/"))
        assert have == want[name], (f"stage {name}: deps lack {sorted(set(want[name]) - set(have))} and list "
                                    f"{sorted(set(have) - set(want[name]))} it never runs; "
                                    "`python -m dyngrasp.infra.layers --write-stage-deps` rewrites them")
        assert all((REPO / f).is_file() for f in have)


def test_a_figure_restyle_reruns_the_figures_stage_only():
    """What the figures notebook promises: figures.py and results.py are read by the stages that draw
    the paper's figures and write RESULTS, the simulation's and training's stages never see them."""
    deps = layers.stage_deps()
    assert [n for n, f in deps.items() if "dyngrasp/report/figures.py" in f] == ["figures"]
    assert "dyngrasp/report/results.py" not in deps["generate_data"] + deps["train_dgqnn"] + deps["hand"]
    assert "dyngrasp/infra/stagerun.py" in deps["planner_benchmark"]  # run by the command (-m), imported by nothing


def test_package_data_is_declared_with_the_module_that_reads_it():
    """Every file of the package that is not Python is a declared data file of a module, so that a stage
    that runs the module depends on it."""
    declared = {f for files in layers.PACKAGE_DATA.values() for f in files}
    data = {p.relative_to(REPO).as_posix() for p in (REPO / "dyngrasp").rglob("*")
            if p.is_file() and p.suffix not in (".py", ".pyc")}
    assert data == declared
    for module, files in layers.PACKAGE_DATA.items():
        text = layers.module_files()[module].read_text()
        assert all(Path(f).name in text for f in files), f"{module} does not name {files}"


def test_writing_stage_deps_replaces_the_library_entries_only(tmp_path):
    src = (REPO / "dvc.yaml").read_text()
    stale = src.replace("      - dyngrasp/__init__.py\n", "      - dyngrasp/__init__.py\n      - dyngrasp/review\n", 1)
    f = tmp_path / "dvc.yaml"
    f.write_text(stale)
    changed = layers.write_stage_deps(f)
    assert changed == ["world"] and f.read_text() == src  # comments, order and every other line kept
    assert layers.write_stage_deps(f) == [] and f.read_text() == src
    f.write_text(src.replace("      - dyngrasp/", "      - dyngraspX/"))
    with pytest.raises(ValueError, match="list no library file"):
        layers.write_stage_deps(f)


def test_command_modules_are_the_python_m_library_modules():
    cmd = "python -m dyngrasp.infra.stagerun x -- python -m pytest && python -m dyngrasp"
    assert layers.command_modules(cmd) == ["dyngrasp.infra.stagerun", "dyngrasp"]


def test_stage_entry_points_are_what_the_command_runs():
    st = {"cmd": "papermill notebooks/06_figures.ipynb reports/06_figures.ipynb -p params_file params.yaml",
          "deps": ["notebooks/06_figures.ipynb", "reports/00b_hand.ipynb", "benchmarks/planner.py", "dyngrasp/sim"]}
    assert [p.relative_to(layers.REPO_ROOT).as_posix() for p in layers.stage_entry_points(st)] == [
        "notebooks/06_figures.ipynb"]  # a report it reads is data, a script it does not run is not code
