import os

os.environ.setdefault("MUJOCO_GL", "egl")  # headless: before anything imports mujoco
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
# every figure the suite draws (the notebooks on tiny parameters, the smoke dvc repro) is refused when
# its texts overlap (dyngrasp.report.plotting.text_overlaps)
os.environ.setdefault("DYNGRASP_CHECK_FIGURES", "raise")

from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from dyngrasp.learn import checkpoints
from dyngrasp.learn import schedule

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO


@pytest.fixture(scope="session")
def checkpoints(tmp_path_factory):
    """Untrained GSNN and DGQNN checkpoints (the plumbing of planning needs no trained weights)."""
    import torch

    from dyngrasp.learn.checkpoints import save_checkpoint  # (this fixture's name hides the module's)
    from dyngrasp.learn.nets import DGQNN, GSNN

    d = tmp_path_factory.mktemp("ckpt")
    torch.manual_seed(0)
    cfg = schedule.TrainConfig(lr=0.01, batch_size=8, epochs=1, momentum=0.0, dropout=0.5)
    save_checkpoint(d / "gsnn.pt", GSNN(), cfg)
    save_checkpoint(d / "dgqnn.pt", DGQNN(), cfg)
    return d
