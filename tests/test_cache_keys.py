"""Result caches are keyed by what their results depend on, the code included: a code change recomputes."""
import numpy as np
import trimesh

from dyngrasp import config
from dyngrasp.evaluate.evaluation import EvalConfig
from dyngrasp.hardware import calibration as cb
from dyngrasp.hardware import robustness
from dyngrasp.hardware.twin import RigGeometry
from dyngrasp.infra import layers
from dyngrasp.sim import objects


def _package(tmp_path, files: dict[str, str]):
    pkg = tmp_path / "dyngrasp"
    for rel, text in files.items():
        f = pkg / rel
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(text)
    return pkg


def test_source_hash_follows_the_closure(tmp_path):
    pkg = _package(tmp_path, {"__init__.py": "", "infra/__init__.py": "", "infra/b.py": "X = 1\n",
                              "infra/c.py": "Y = 1\n", "sim/__init__.py": "",
                              "sim/a.py": "def f():\n    from dyngrasp.infra.b import X\n"})
    h0 = layers.source_hash(["dyngrasp.sim.a"], pkg)
    (pkg / "infra" / "c.py").write_text("Y = 2\n")  # not imported by a: same key
    assert layers.source_hash(["dyngrasp.sim.a"], pkg) == h0
    (pkg / "infra" / "b.py").write_text("X = 2\n")  # imported inside a function of a: a new key
    assert layers.source_hash(["dyngrasp.sim.a"], pkg) != h0


def test_twin_trial_cache_key_covers_the_code(monkeypatch):
    study = robustness.TwinStudyConfig(objects=("d_cups",), placements=1, levels={"calibration_mm": (0, 5)})
    eval_cfg = EvalConfig.from_params(config.load_params())
    g = RigGeometry()
    cal = cb.Calibration(g.T_table_camera(), g.T_table_base(), g.intrinsics, {})
    k0 = robustness.study_key(study, eval_cfg, cal)
    assert robustness.study_key(study, eval_cfg, cal) == k0
    monkeypatch.setattr(layers, "source_hash", lambda modules, root=None: "changed-code")
    assert robustness.study_key(study, eval_cfg, cal) != k0
    monkeypatch.undo()
    import dyngrasp.infra.io as io

    monkeypatch.setattr(io, "tree_sha256", lambda folder: "changed-hand")
    assert robustness.study_key(study, eval_cfg, cal) != k0  # the hand's model files are part of the key


def test_tree_digest_covers_inputs_not_notes(tmp_path):
    from dyngrasp.infra.io import tree_sha256

    (tmp_path / "a.xml").write_text("<a/>")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "b.obj").write_text("v 0 0 0")
    h0 = tree_sha256(tmp_path)
    (tmp_path / "README.md").write_text("notes")
    (tmp_path / ".hidden").write_text("x")
    assert tree_sha256(tmp_path) == h0
    (tmp_path / "sub" / "b.obj").write_text("v 0 0 1")
    assert tree_sha256(tmp_path) != h0
    (tmp_path / "sub" / "b.obj").write_text("v 0 0 0")
    (tmp_path / "sub" / "b.obj").rename(tmp_path / "sub" / "c.obj")  # a renamed input is a new input
    assert tree_sha256(tmp_path) != h0
    # what counts as a note is the caller's: here every .obj is left out too
    h1 = tree_sha256(tmp_path, exclude=lambda rel: rel.suffix in (".md", ".obj") or rel.name.startswith("."))
    (tmp_path / "sub" / "c.obj").write_text("v 1 1 1")
    assert tree_sha256(tmp_path, exclude=lambda rel: rel.suffix in (".md", ".obj") or rel.name.startswith(".")) == h1


def test_decomposition_cache_key_covers_the_code(monkeypatch, tmp_path):
    mesh = trimesh.creation.box((0.02, 0.03, 0.04))
    p0 = objects.decomposition_cache_path(mesh, cache_dir=tmp_path)
    assert objects.decomposition_cache_path(mesh, cache_dir=tmp_path) == p0
    monkeypatch.setattr(objects, "decomposition_code_key", lambda: "coacd 0.0; other code")
    assert objects.decomposition_cache_path(mesh, cache_dir=tmp_path) != p0
    moved = mesh.copy()
    moved.vertices = moved.vertices + np.array([0.001, 0.0, 0.0])
    assert objects.decomposition_cache_path(moved, cache_dir=tmp_path) != objects.decomposition_cache_path(
        mesh, cache_dir=tmp_path)
