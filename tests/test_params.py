import copy

import pytest
import yaml

from dyngrasp import config
from dyngrasp.infra import checks


@pytest.fixture(scope="module")
def good():
    return config.load_params()


def _write(tmp_path, params):
    f = tmp_path / "params.yaml"
    f.write_text(yaml.safe_dump(params))
    return f


def test_default_params_are_valid(good):
    assert good["world"]["n_perception_objects"] >= 1


@pytest.mark.parametrize("edit, message", [
    (lambda p: p["world"].update(n_perception_objects=-5), "world.n_perception_objects = -5 must be >= 1"),
    (lambda p: p["world"].update(n_perception_objects=2.5), "must be an integer"),
    (lambda p: p["objects"].update(density_kg_m3=[900, 300]), "objects.density_kg_m3.*inverted"),
    (lambda p: p["objects"]["sizes"]["box"].update(x=[0.1, 0.02]), "objects.sizes.box.x.*inverted"),
    (lambda p: p["objects"]["sizes"].update(torus={"r": [0.01, 0.02]}), "unknown shape type"),
    (lambda p: p["objects"]["sizes"].pop("card"), "no entry for shape type 'card'"),
    (lambda p: p["scene"].update(camera_height_m="high"), "scene.camera_height_m must be a number"),
    (lambda p: p["scene"].update(camera_fovy_deg=float("nan")), "must be finite"),
    (lambda p: p.pop("world"), "missing section 'world'"),
    (lambda p: p["hand_study"].update(card_actions=0), "hand_study.card_actions = 0 must be >= 1"),
    (lambda p: p["hand_study"].update(n_ycb=-1), "hand_study.n_ycb = -1 must be >= 0"),
    (lambda p: p["hand_study"].update(reach_actions=0), "hand_study.reach_actions = 0 must be >= 1"),
    (lambda p: p["train"]["dgqnn"].update(view_cell_m=0.005), "train.dgqnn.view_cell_m must be 0 or one of"),
    (lambda p: p["train"]["gsnn"].update(class_weight="inverse"), "train.gsnn.class_weight must be none or balanced"),
    (lambda p: p["train"]["dgqnn"].update(members=0), "train.dgqnn.members = 0 must be >= 1"),
    (lambda p: p["train"]["gsnn"].update(flip_augment="yes"), "train.gsnn.flip_augment must be true or false"),
    (lambda p: p["train"]["onpolicy"].update(n_top=11), "train.onpolicy.n_top .11. exceeds grasps_per_object"),
    (lambda p: p["train"]["onpolicy"].update(rounds=-1), "train.onpolicy.rounds = -1 must be >= 0"),
    (lambda p: p["data"].update(gesture_balance="true"), "data.gesture_balance must be true or false"),
])
def test_bad_params(tmp_path, good, edit, message):
    bad = copy.deepcopy(good)
    edit(bad)
    with pytest.raises(checks.ParamsError, match=message):
        config.load_params(_write(tmp_path, bad))


def test_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="params file not found"):
        config.load_params(tmp_path / "nope.yaml")


def test_not_yaml(tmp_path):
    f = tmp_path / "params.yaml"
    f.write_text("seed: [1, 2\n")
    with pytest.raises(checks.ParamsError, match="not valid YAML"):
        config.load_params(f)
