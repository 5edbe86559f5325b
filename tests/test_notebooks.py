"""Every notebook executes with papermill on tiny parameters (a broken notebook fails CI)."""
import json
from pathlib import Path

import nbformat
import papermill
import pytest

REPO = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((REPO / "notebooks").glob("*.ipynb"))

# tiny parameters per notebook; output paths are redirected into the test's tmp folder
TINY = {
    "00_world.ipynb": lambda tmp: {
        "params_file": str(REPO / "params.yaml"), "n_perception_objects": 7, "settle_s": 0.2,
        "fig_dir": str(tmp / "figures"), "metrics_file": str(tmp / "metrics" / "world.json"),
        "errors_file": str(tmp / "metrics" / "perception_errors.csv"),
    },
}


def test_every_notebook_has_tiny_parameters():
    assert NOTEBOOKS, "no notebooks found"
    assert {nb.name for nb in NOTEBOOKS} <= set(TINY)


@pytest.mark.parametrize("nb", NOTEBOOKS, ids=lambda p: p.name)
def test_source_notebook_is_clean(nb):
    """Sources are committed without outputs and have a tagged parameters cell."""
    node = nbformat.read(nb, as_version=4)
    assert all(not c.get("outputs") for c in node.cells if c.cell_type == "code")
    assert any("parameters" in c.metadata.get("tags", []) for c in node.cells)


@pytest.mark.parametrize("nb", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_executes(nb, tmp_path):
    out = tmp_path / nb.name
    papermill.execute_notebook(str(nb), str(out), parameters=TINY[nb.name](tmp_path),
                               kernel_name="python3", cwd=str(tmp_path), progress_bar=False)
    executed = nbformat.read(out, as_version=4)
    errors = [o for c in executed.cells for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors
    if nb.name == "00_world.ipynb":
        m = json.loads((tmp_path / "metrics" / "world.json").read_text())
        assert m["n_actuators"] == 6
        assert m["perception"]["n_objects"] == 7
        for f in ("fig2_gestures.png", "world_depth.png", "perception_errors.png"):
            assert (tmp_path / "figures" / f).stat().st_size > 10_000
