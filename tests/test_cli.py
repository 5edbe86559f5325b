"""The command line ``python -m dyngrasp evaluate``: which objects a folder holds, their masses,
selection (--test50, --list), workers, convex decomposition before the evaluation (presets,
cache, parallel), checkpoints, errors."""
import hashlib
import json
import os
import shutil
from dataclasses import replace

import numpy as np
import pytest
import trimesh

from dyngrasp import __main__ as cli
from dyngrasp import config
from dyngrasp.evaluate import evaluation
from dyngrasp.sim import objects
from dyngrasp.__main__ import main
from dyngrasp.infra.paths import YCB_DIR
from dyngrasp.evaluate.evaluation import EvalConfig
from dyngrasp.infra import paths


@pytest.fixture
def coacd_cache(tmp_path, monkeypatch):
    """convex_decomposition's default cache in a tmp folder (this process only)."""
    monkeypatch.setattr(objects, "CACHE_DIR", tmp_path / "cache")
    return tmp_path / "cache" / "coacd"


def lshape(arm: float = 0.06, width: float = 0.02, height: float = 0.02) -> trimesh.Trimesh:
    """A non-convex L-shaped prism (two bars at a right angle)."""
    a, w = arm, width
    v = np.array([(0, 0), (a, 0), (a, w), (w, w), (w, a), (0, a)], float)
    f = np.array([(0, 1, 2), (0, 2, 3), (0, 3, 4), (0, 4, 5)])
    return trimesh.creation.extrude_triangulation(v, f, height)


def fake_run_trial(args):
    """Rows like evaluation.run_trial's, without simulating (the object is built for its mass)."""
    source, cfg, set_index, k, t = args
    obj = source.build(cfg.seed)
    return [{"test_set": source.test_set, "object": source.name, "object_index": k, "trial": t, "method": m,
             "mass_kg": obj.mass, "longest_m": float(obj.extents.max()), "success": True, "failure": "",
             "plan_time_s": 0.01, "q1_after_lift": 0.1} for m in cfg.methods]


def run(args, checkpoints, out=None, extra=()):
    argv = ["evaluate", *args, "--trials", "1", "--workers", "0", "--quiet", "--checkpoints", str(checkpoints),
            *extra]
    if out is not None:
        argv += ["--out", str(out)]
    return main(argv)


def copy_ycb(dst, *names):
    dst.mkdir(exist_ok=True)
    for n in names:
        shutil.copytree(YCB_DIR / n, dst / n)
    return dst


# --------------------------------------------------------------------------- which objects

def test_object_folder_is_one_object_with_its_catalogue_mass(tmp_path, checkpoints, capsys):
    srcs = evaluation.folder_sources(YCB_DIR / "mug")
    assert [s.name for s in srcs] == ["mug"]  # not mesh + 4 hulls
    assert srcs[0].mass == objects.ycb_index()["mug"]["mass_kg"] and srcs[0].mass_source == "objects.json"
    out = tmp_path / "r.json"
    assert run(["--objects", str(YCB_DIR / "mug"), "--methods", "centroid"], checkpoints, out) == 0
    res = json.loads(out.read_text())
    assert [o["object"] for o in res["methods"]["centroid"]["per_object"]] == ["mug"]
    assert len(res["trials"]) == 1
    mass = objects.ycb_index()["mug"]["mass_kg"]
    assert res["objects"] == [{"object": "mug", "path": str(YCB_DIR / "mug"), "mass_kg": mass,
                               "mass_source": "objects.json", "collision": "hull files", "n_hulls": 4}]
    assert res["trials"][0]["mass_kg"] == pytest.approx(mass) and res["trials"][0]["mass_source"] == "objects.json"
    assert res["decomposition"]["preset"] == "default" and res["decomposition"]["decomposed"] == []
    printed = capsys.readouterr().out
    assert "mug" in printed and "objects.json" in printed and f"{mass:.4f}" in printed


def test_hull_files_are_never_objects(tmp_path):
    d = tmp_path / "objs"
    d.mkdir()
    trimesh.creation.box((0.05, 0.04, 0.03)).export(d / "box.stl")
    for name in ("hull_0.stl", "HULL_1.STL", "hull_2.obj"):
        trimesh.creation.box((0.01, 0.01, 0.01)).export(d / name)
    (d / "notes.txt").write_text("not a mesh")
    shutil.copytree(YCB_DIR / "mug", d / "cup")
    (d / "empty").mkdir()
    srcs = evaluation.folder_sources(d)
    assert [s.name for s in srcs] == ["box", "cup"]
    assert [s.mass_source for s in srcs] == ["density x volume"] * 2  # no objects.json here
    assert evaluation.decomposition_meshes(srcs) == [(str(d / "box.stl"), 1.0)]  # cup has hull files


def test_cli_evaluates_a_folder_and_skips_a_broken_mesh(tmp_path, checkpoints, capsys, coacd_cache):
    objs = tmp_path / "objs"
    objs.mkdir()
    trimesh.creation.box((0.05, 0.04, 0.03)).export(objs / "box.stl")
    trimesh.creation.cylinder(radius=0.02, height=0.08, sections=24).export(objs / "rod.obj")
    (objs / "broken.stl").write_text("this is not a mesh")
    out = tmp_path / "results.json"
    rc = run(["--objects", str(objs), "--methods", "ours,centroid"], checkpoints, out)
    assert rc == 0
    captured = capsys.readouterr()
    assert "skipped broken" in captured.err
    res = json.loads(out.read_text())
    assert 0.0 <= res["success_rate"] <= 1.0
    assert {o["object"] for o in res["methods"]["ours"]["per_object"]} == {"box", "rod"}
    assert res["skipped_objects"][0]["object"] == "broken"
    assert len(res["trials"]) == 4  # 2 objects x 1 trial x 2 methods
    assert "box" in captured.out and "rod" in captured.out
    box = next(o for o in res["objects"] if o["object"] == "box")
    assert box["mass_source"] == "density x volume" and box["density_kg_m3"] == 500.0
    assert box["mass_kg"] == pytest.approx(500.0 * 0.05 * 0.04 * 0.03)
    assert box["collision"] == "convex mesh"


def test_cli_trials_are_those_of_evaluate(tmp_path, checkpoints, monkeypatch):
    """The CLI's own trial loop (for its per-trial progress bar) gives evaluation.evaluate's rows."""
    objs = tmp_path / "objs"
    objs.mkdir()
    trimesh.creation.box((0.05, 0.04, 0.03)).export(objs / "box.stl")
    out = tmp_path / "r.json"
    assert run(["--objects", str(objs), "--methods", "centroid"], checkpoints, out) == 0
    cli_rows = json.loads(out.read_text())["trials"]
    cfg = replace(EvalConfig.from_params(config.load_params()), trials=1, methods=("centroid",), seed=11,
                  gsnn_checkpoint=str(checkpoints / "gsnn.pt"), dgqnn_checkpoint=str(checkpoints / "dgqnn.pt"))
    df, _ = evaluation.evaluate({"files": evaluation.folder_sources(objs)}, cfg, progress=False)
    ref = json.loads(df.to_json(orient="records"))

    def strip(rows):
        return [{k: (round(v, 5) if isinstance(v, float) else v) for k, v in r.items()
                 if "time" not in k and k != "mass_source"} for r in rows]

    assert strip(cli_rows) == strip(ref)


# --------------------------------------------------------------------------- masses and selection

def _catalogue(tmp_path):
    d = copy_ycb(tmp_path / "objs", "mug", "apple", "golf_ball")
    index = {"mug": {"mass_kg": 0.2, "test50": True}, "apple": {"mass_kg": 0.15, "test50": False},
             "golf_ball": {"test50": True}}  # no mass: density x volume
    (d / "objects.json").write_text(json.dumps(index))
    return d


def test_objects_json_masses_are_used_and_reported(tmp_path, checkpoints, monkeypatch, capsys):
    d = _catalogue(tmp_path)
    srcs = {s.name: s for s in evaluation.folder_sources(d)}
    assert (srcs["mug"].mass, srcs["mug"].mass_source) == (0.2, "objects.json")
    assert (srcs["apple"].mass, srcs["apple"].mass_source) == (0.15, "objects.json")
    assert (srcs["golf_ball"].mass, srcs["golf_ball"].mass_source) == (None, "density x volume")
    assert srcs["mug"].build().mass == pytest.approx(0.2)
    over = evaluation.folder_sources(d, mass=0.05)
    assert {(s.mass, s.mass_source) for s in over} == {(0.05, "--mass")}

    monkeypatch.setattr(evaluation, "run_trial", fake_run_trial)
    out = tmp_path / "r.json"
    assert run(["--objects", str(d), "--methods", "ours"], checkpoints, out) == 0
    res = json.loads(out.read_text())
    got = {o["object"]: (o["mass_kg"], o["mass_source"]) for o in res["objects"]}
    golf = srcs["golf_ball"].build().mass
    assert got == {"mug": (0.2, "objects.json"), "apple": (0.15, "objects.json"),
                   "golf_ball": (pytest.approx(golf, abs=2e-6), "density x volume")}
    per = {o["object"]: (o["mass_kg"], o["mass_source"]) for o in res["methods"]["ours"]["per_object"]}
    assert per == got
    assert {r["object"]: r["mass_source"] for r in res["trials"]} == {n: v[1] for n, v in got.items()}
    lines = {ln.split()[0]: ln for ln in capsys.readouterr().out.splitlines() if ln.split()}
    assert "0.2000" in lines["mug"] and "objects.json" in lines["mug"]
    assert "density x volume" in lines["golf_ball"]

    assert run(["--objects", str(d), "--methods", "ours", "--mass", "0.3"], checkpoints, out) == 0
    res = json.loads(out.read_text())
    assert {(o["mass_kg"], o["mass_source"]) for o in res["objects"]} == {(0.3, "--mass")}


def test_test50_restricts_to_the_catalogue_test_objects(tmp_path, checkpoints, monkeypatch, capsys):
    d = _catalogue(tmp_path)
    assert [s.name for s in evaluation.folder_sources(d, test50=True)] == ["golf_ball", "mug"]
    assert [s.name for s in evaluation.folder_sources(YCB_DIR, test50=True)] == objects.ycb_test50()
    monkeypatch.setattr(evaluation, "run_trial", fake_run_trial)
    out = tmp_path / "r.json"
    assert run(["--objects", str(d), "--test50"], checkpoints, out) == 0
    res = json.loads(out.read_text())
    assert sorted(o["object"] for o in res["objects"]) == ["golf_ball", "mug"]
    assert res["selection"]["test50"] is True

    (d / "objects.json").unlink()
    out.unlink()
    assert run(["--objects", str(d), "--test50"], checkpoints, out) == 2
    err = capsys.readouterr().err
    assert "--test50" in err and "objects.json" in err and not out.exists()


def test_list_restricts_to_the_named_objects_and_rejects_unknown_names(tmp_path, checkpoints, monkeypatch,
                                                                     capsys):
    d = _catalogue(tmp_path)
    names = tmp_path / "names.txt"
    names.write_text("# my selection\nmug\n\n  apple   # the red one\nmug\n")
    assert evaluation.read_name_list(names) == ["mug", "apple"]
    assert [s.name for s in evaluation.folder_sources(d, names=["mug", "apple"])] == ["apple", "mug"]
    assert [s.name for s in evaluation.folder_sources(d, names=["mug", "apple"], test50=True)] == ["mug"]
    monkeypatch.setattr(evaluation, "run_trial", fake_run_trial)
    out = tmp_path / "r.json"
    assert run(["--objects", str(d), "--list", str(names)], checkpoints, out) == 0
    assert sorted(o["object"] for o in json.loads(out.read_text())["objects"]) == ["apple", "mug"]

    out.unlink()
    names.write_text("mug\nbanana\nteapot\n")
    assert run(["--objects", str(d), "--list", str(names)], checkpoints, out) == 2
    err = capsys.readouterr().err
    assert "banana" in err and "teapot" in err and "mug," not in err.split("(it has")[0]
    assert not out.exists()
    assert run(["--objects", str(d), "--list", str(tmp_path / "none.txt")], checkpoints, out) == 2
    assert "name list not found" in capsys.readouterr().err


# --------------------------------------------------------------------------- workers and progress

def test_workers_default_to_the_cores(tmp_path, checkpoints, monkeypatch):
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1, 2}, raising=False)
    assert cli.default_workers() == 3
    monkeypatch.delattr(os, "sched_getaffinity", raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: 5)
    assert cli.default_workers() == 5
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: set(range(7)), raising=False)

    seen = {}

    def fake_trials(jobs, workers, progress, executor=None):
        seen["trials"] = executor.workers
        assert executor.kind == "local" and workers == executor.workers
        return [r for j in jobs for r in fake_run_trial(j)]

    def fake_pre(meshes, preset="default", n_workers=0, cache_dir=None, progress=True):
        seen["decomposition"] = n_workers
        return {"preset": preset, "decomposed": [], "cached": [], "convex": [], "unreadable": [], "failed": {}}

    monkeypatch.setattr(evaluation, "run_trials", fake_trials)
    monkeypatch.setattr(objects, "predecompose", fake_pre)
    out = tmp_path / "r.json"
    argv = ["evaluate", "--objects", str(YCB_DIR / "mug"), "--trials", "1", "--quiet", "--checkpoints",
            str(checkpoints), "--out", str(out)]
    assert main(argv) == 0
    assert seen == {"trials": 7, "decomposition": 7}
    assert json.loads(out.read_text())["workers"] == 7
    assert main(argv + ["--workers", "0"]) == 0 and seen == {"trials": 0, "decomposition": 0}


def test_progress_bar_counts_trials(tmp_path, checkpoints, monkeypatch, capsys):
    monkeypatch.setattr(evaluation, "run_trial", fake_run_trial)
    out = tmp_path / "r.json"
    argv = ["evaluate", "--objects", str(YCB_DIR / "mug"), "--trials", "3", "--workers", "0",
            "--checkpoints", str(checkpoints), "--out", str(out)]
    assert main(argv) == 0
    printed = capsys.readouterr().out  # not a terminal: the summary line of progress.bar
    assert "evaluation: 3 trial in" in printed and "per second" in printed
    seen = []
    from dyngrasp.infra import executors

    real = executors.progress_bar  # the CLI runs its trials through executors.run_shards, as evaluation.evaluate does
    monkeypatch.setattr(executors, "progress_bar", lambda *a, **kw: seen.append(kw) or real(*a, **kw))
    assert main(argv) == 0
    assert seen[-1]["unit"] == "trial" and seen[-1]["desc"] == "evaluation"


# --------------------------------------------------------------------------- convex decomposition

def test_decomposition_presets_have_their_own_cache_entries(tmp_path, monkeypatch):
    import coacd

    assert set(objects.DECOMPOSITION_PRESETS) == {"default", "fast"}
    mesh = lshape()
    assert objects.needs_decomposition(mesh)
    cache = tmp_path / "c"
    default = objects.decomposition_cache_path(mesh, cache_dir=cache)
    fast = objects.decomposition_cache_path(mesh, cache_dir=cache, preset="fast")
    assert default != fast
    # the default preset's key: the mesh, [max_hulls, threshold] and the code that decomposes it
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(mesh.vertices, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes())
    h.update(json.dumps([8, 0.08]).encode())
    h.update(objects.decomposition_code_key().encode())
    assert default.name == f"{h.hexdigest()[:24]}.npz"

    calls = []
    real = coacd.run_coacd
    monkeypatch.setattr(coacd, "run_coacd", lambda m, **kw: calls.append(kw) or real(m, **kw))
    a = objects.convex_decomposition(mesh, cache_dir=cache)
    b = objects.convex_decomposition(mesh, cache_dir=cache, preset="fast")
    assert default.exists() and fast.exists() and len(list(cache.glob("*.npz"))) == 2
    assert len(a) > 1 and len(b) > 1 and all(hm.is_convex for hm in a + b)
    assert calls[0] == {"threshold": 0.08, "max_convex_hull": 8, "seed": 0}
    fast_kw = objects.DECOMPOSITION_PRESETS["fast"]
    assert calls[1]["threshold"] == fast_kw["threshold"] > 0.08
    assert calls[1]["max_convex_hull"] == fast_kw["max_hulls"] < 8
    assert calls[1]["preprocess_resolution"] < 50 and calls[1]["resolution"] < 2000
    # both are read back from the cache, CoACD is not run again
    monkeypatch.setattr(coacd, "run_coacd", lambda *a, **kw: pytest.fail("CoACD ran on a cached mesh"))
    assert len(objects.convex_decomposition(mesh, cache_dir=cache)) == len(a)
    assert len(objects.convex_decomposition(mesh, cache_dir=cache, preset="fast")) == len(b)
    with pytest.raises(ValueError, match="unknown decomposition preset"):
        objects.convex_decomposition(mesh, cache_dir=cache, preset="slow")


def _meshes(d):
    d.mkdir()
    paths = {}
    for name, arm in (("l1", 0.06), ("l2", 0.07), ("l3", 0.08)):
        paths[name] = d / f"{name}.stl"
        lshape(arm).export(paths[name])
    paths["box"] = d / "box.stl"
    trimesh.creation.box((0.05, 0.04, 0.03)).export(paths["box"])
    paths["broken"] = d / "broken.stl"
    paths["broken"].write_text("not a mesh")
    return paths


def test_predecompose_runs_only_on_meshes_lacking_a_cache_entry(tmp_path, monkeypatch):
    p = _meshes(tmp_path / "m")
    cache = tmp_path / "c"
    objects.convex_decomposition(objects._load_trimesh(p["l1"], 1.0), cache_dir=cache, preset="fast")
    before = {f: f.stat().st_mtime_ns for f in cache.glob("*.npz")}
    ran = []
    real = objects._decompose_file
    monkeypatch.setattr(objects, "_decompose_file", lambda job: ran.append(job[0]) or real(job))
    pre = objects.predecompose([(p[n], 1.0) for n in ("l1", "l2", "box", "broken")], preset="fast",
                               cache_dir=cache, n_workers=0, progress=False)
    assert ran == [str(p["l2"])]
    assert pre["decomposed"] == [str(p["l2"])] and pre["cached"] == [str(p["l1"])]
    assert pre["convex"] == [str(p["box"])] and pre["unreadable"] == [str(p["broken"])] and not pre["failed"]
    assert {f: f.stat().st_mtime_ns for f in before} == before  # the cached entry was left alone
    assert len(list(cache.glob("*.npz"))) == 2
    # the default preset has entries of its own: nothing cached yet
    assert objects.predecompose([(p["l1"], 1.0)], cache_dir=cache, n_workers=0, progress=False)["cached"] == []


def test_predecompose_in_parallel_with_a_bar_per_mesh(tmp_path, capsys):
    p = _meshes(tmp_path / "m")
    cache = tmp_path / "c"
    objects.convex_decomposition(objects._load_trimesh(p["l1"], 1.0), cache_dir=cache, preset="fast")
    meshes = [(p[n], 1.0) for n in ("l1", "l2", "l3", "box")]
    pre = objects.predecompose(meshes, preset="fast", cache_dir=cache, n_workers=2)
    assert pre["decomposed"] == [str(p["l2"]), str(p["l3"])] and pre["cached"] == [str(p["l1"])]
    assert "convex decomposition: 2 mesh in" in capsys.readouterr().out
    assert len(list(cache.glob("*.npz"))) == 3 and not list(cache.glob("*tmp*"))
    again = objects.predecompose(meshes, preset="fast", cache_dir=cache, n_workers=2)
    assert again["decomposed"] == [] and len(again["cached"]) == 3
    assert capsys.readouterr().out == ""  # nothing to do: no bar


def test_cli_decomposes_first_with_the_chosen_preset(tmp_path, checkpoints, monkeypatch, coacd_cache, capsys):
    d = tmp_path / "objs"
    d.mkdir()
    lshape().export(d / "ell.stl")
    shutil.copytree(YCB_DIR / "mug", d / "mug")
    monkeypatch.setattr(evaluation, "run_trial", fake_run_trial)
    out = tmp_path / "r.json"
    assert run(["--objects", str(d), "--decomposition", "fast"], checkpoints, out) == 0
    res = json.loads(out.read_text())
    assert res["decomposition"]["preset"] == "fast"
    assert res["decomposition"]["settings"] == objects.decomposition_settings("fast")
    assert res["decomposition"]["decomposed"] == [str(d / "ell.stl")]
    coll = {o["object"]: o["collision"] for o in res["objects"]}
    assert coll == {"ell": "CoACD (fast)", "mug": "hull files"}
    assert "preset fast" in capsys.readouterr().out
    assert len(list(coacd_cache.glob("*.npz"))) == 1
    assert run(["--objects", str(d), "--decomposition", "fast"], checkpoints, out) == 0
    res = json.loads(out.read_text())
    assert res["decomposition"]["decomposed"] == [] and res["decomposition"]["cached"] == [str(d / "ell.stl")]
    assert run(["--objects", str(d)], checkpoints, out) == 0  # default preset: its own entry
    assert json.loads(out.read_text())["decomposition"]["decomposed"] == [str(d / "ell.stl")]
    assert len(list(coacd_cache.glob("*.npz"))) == 2


# --------------------------------------------------------------------------- checkpoints and errors

def test_missing_checkpoint_says_which_file_and_how_to_get_it(tmp_path, checkpoints, monkeypatch, capsys):
    ck = tmp_path / "ck"
    ck.mkdir()
    out = tmp_path / "r.json"
    assert run(["--objects", str(YCB_DIR / "mug")], ck, out) == 2
    err = capsys.readouterr().err
    assert str(ck / "gsnn.pt") in err and "dvc repro train_gsnn" in err and "--checkpoints" in err
    shutil.copy(checkpoints / "gsnn.pt", ck / "gsnn.pt")
    assert run(["--objects", str(YCB_DIR / "mug")], ck, out) == 2
    err = capsys.readouterr().err
    assert str(ck / "dgqnn.pt") in err and "dvc repro train_dgqnn" in err
    assert not out.exists()
    # the default is the repository's models/ folder
    params = str(paths.REPO_ROOT / "params.yaml")
    monkeypatch.setattr(cli, "REPO_ROOT", tmp_path)
    assert main(["evaluate", "--objects", str(YCB_DIR / "mug"), "--out", str(out), "--params", params]) == 2
    err = capsys.readouterr().err
    assert "checkpoint models/gsnn.pt not found" in err and "git checkout -- models/gsnn.pt" in err


def test_cli_rejects_bad_arguments(tmp_path, checkpoints, capsys):
    out = tmp_path / "r.json"
    empty = tmp_path / "empty"
    empty.mkdir()
    cases = [
        (["--objects", str(tmp_path / "nowhere")], "objects folder not found"),
        (["--objects", str(empty)], "no objects"),
        (["--objects", str(YCB_DIR / "mug"), "--scale", "-1"], "--scale must be positive"),
        (["--objects", str(YCB_DIR / "mug"), "--mass", "0"], "--mass must be positive"),
        (["--objects", str(YCB_DIR / "mug"), "--trials", "0"], "--trials must be a positive"),
        (["--objects", str(YCB_DIR / "mug"), "--trials", "-2"], "--trials must be a positive"),
        (["--objects", str(YCB_DIR / "mug"), "--workers", "-1"], "--workers must be"),
        (["--objects", str(YCB_DIR / "mug"), "--scheduler", "node7:8786"], "--scheduler: Dask scheduler address"),
        (["--objects", str(YCB_DIR / "mug"), "--methods", "magic"], "unknown evaluation method"),
        (["--objects", str(empty), "--test50"], "--test50 needs an objects.json"),
    ]
    for args, message in cases:
        argv = ["evaluate", *args, "--out", str(out), "--checkpoints", str(checkpoints), "--quiet"]
        assert main(argv) == 2, args
        err = capsys.readouterr().err
        assert err.startswith("error: ") and message in err, (args, err)
    with pytest.raises(SystemExit) as exc:
        main(["evaluate", "--objects", str(empty), "--decomposition", "slow"])
    assert exc.value.code == 2
    assert not out.exists()


def test_a_fresh_clone_evaluates_with_the_committed_checkpoints(tmp_path, capsys):
    """No --checkpoints: the trained networks committed under models/ plan a real grasp."""
    if not (paths.REPO_ROOT / "models" / "gsnn.pt").is_file():
        pytest.skip("no committed checkpoints in this tree")
    out = tmp_path / "r.json"
    argv = ["evaluate", "--objects", str(YCB_DIR / "mug"), "--trials", "1", "--workers", "0", "--quiet",
            "--out", str(out)]
    assert main(argv) == 0
    res = json.loads(out.read_text())
    assert res["by_method"]["ours"]["n_trials"] == 1 and res["objects"][0]["mass_source"] == "objects.json"
    assert "mug" in capsys.readouterr().out


def test_a_slow_loop_reports_seconds_per_item(capsys, monkeypatch):
    """'28 mesh in 898.1 s (32.1 s per mesh)', not '(0.0 per second)'; fast loops keep items per second."""
    from dyngrasp.infra import progress

    clock = iter([0.0, 898.1, 0.0, 2.0])
    monkeypatch.setattr(progress.time, "perf_counter", lambda: next(clock))
    b = progress.SummaryBar(total=28, desc="convex decomposition", unit="mesh")
    b.update(28)
    b.close()
    fast = progress.SummaryBar(total=10, desc="episodes", unit="episode")
    fast.update(10)
    fast.close()
    out = capsys.readouterr().out
    assert "convex decomposition: 28 mesh in 898.1 s (32.1 s per mesh)" in out
    assert "episodes: 10 episode in 2.0 s (5.0 per second)" in out
