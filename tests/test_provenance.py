"""Provenance: every timing file measured here names the machine, the library builds, the threads and
the commit; differences between two records are the ones that change floating-point paths."""
import json

from dyngrasp.infra import provenance, timings


def test_a_timing_file_carries_the_provenance(tmp_path):
    f = timings.write_timings(tmp_path / "t.json", {"wall_s": 1.0})
    d = json.loads(f.read_text())
    p = d["provenance"]
    assert set(p) == {"machine", "libraries", "threads", "code"}
    m = p["machine"]
    assert m["cpu_model"] and m["cores"] >= 1 and isinstance(m["vector_extensions"], list)
    for pkg in ("mujoco", "torch", "numpy"):
        assert p["libraries"][pkg], pkg
    assert p["libraries"]["numpy_blas"] and p["libraries"]["torch_math_library"]
    assert set(provenance.THREAD_VARS) <= set(p["threads"])
    assert len(p["code"]["git_commit"] or "") in (0, 40)
    assert d["cpu"] == timings.cpu_name()


def test_times_measured_elsewhere_get_no_provenance_of_this_machine(tmp_path):
    f = timings.write_timings(tmp_path / "t.json", {"wall_s": 1.0}, cpu="Intel Xeon, 2 cores")
    d = json.loads(f.read_text())
    assert d["cpu"] == "Intel Xeon, 2 cores" and "provenance" not in d


def test_differences_name_what_changes_floating_point_paths():
    a = provenance.provenance()
    assert provenance.differences(a, a) == []
    b = json.loads(json.dumps(a))
    b["machine"]["cpu_model"] = "Intel(R) Xeon(R) Processor"
    b["machine"]["vector_extensions"] = a["machine"]["vector_extensions"] + ["avx512f"]
    b["machine"]["os"] = "another kernel"  # reported, not a floating-point path
    b["libraries"]["numpy_blas"] = "openblas 0.3.20"
    d = provenance.differences(a, b)
    assert len(d) == 3
    assert d[0].startswith("cpu_model: ") and d[0].endswith("-> Intel(R) Xeon(R) Processor")
    assert any(x.startswith("vector_extensions:") and "avx512f" in x for x in d)
    assert provenance.differences(None, a) == ["provenance: not recorded by the committed run"]


def test_describe_is_one_line_with_the_cpu_and_libraries():
    line = provenance.describe(provenance.provenance())
    assert "\n" not in line and "MuJoCo" in line and "PyTorch" in line and "cores" in line
    assert provenance.describe(None) == "not recorded"


def test_describe_leaves_the_commit_to_the_records():
    """A report header names the machine and the library builds, not the development commit (the
    timing records keep it; dvc.lock identifies the code)."""
    p = provenance.provenance()
    p["code"] = {"git_commit": "7b337a8" + "0" * 33, "git_dirty": True}
    line = provenance.describe(p)
    assert "commit" not in line and "7b337a8" not in line and "uncommitted" not in line


def test_the_cpu_line_has_one_home():
    m = provenance.machine()
    assert timings.cpu_name() == provenance.cpu_line(m) == f"{m['cpu_model']}, {m['cores']} cores"


def test_the_mkl_version_is_a_version():
    mkl = provenance.libraries()["torch_math_library"]
    assert mkl in ("MKL", "no MKL") or (mkl.startswith("MKL ") and "Product" not in mkl
                                        and mkl.split()[1][0].isdigit())
