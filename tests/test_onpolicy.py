"""On-policy rounds: the model's own best candidates, labelled by the same episode."""
import numpy as np
import pandas as pd
import pytest
import torch

from dyngrasp.datasets import dataset, onpolicy
from dyngrasp.learn import nets, training
from dyngrasp.learn import checkpoints
from dyngrasp.learn import schedule
from dyngrasp.infra import io


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    torch.manual_seed(0)
    path = tmp_path_factory.mktemp("models") / "dgqnn.pt"
    checkpoints.save_checkpoint(path, nets.DGQNN(view_cell_m=0.004),
                             schedule.TrainConfig(lr=0.01, batch_size=4, epochs=1, momentum=0.0, view_cell_m=0.004))
    return path


def _cfg(checkpoint, **kw):
    base = dataset.GenConfig(kind="grasp", n_objects=1, grasps_per_object=3, objects_per_shard=2, settle_s=0.2)
    return onpolicy.round_config(base, checkpoint, kw.pop("round_index", 1), kw.pop("n_objects", 3),
                                 kw.pop("seed", 5), kw.pop("n_top", 2), **kw)


def _rows(out):
    return dataset.load(out).drop(columns=["sim_time_s"]).reset_index(drop=True)


@pytest.fixture(scope="module")
def reference(checkpoint, tmp_path_factory):
    out = tmp_path_factory.mktemp("round") / "r"
    onpolicy.generate_round(_cfg(checkpoint), out, progress=False)
    return out


def test_round_rows_record_policy_rank_and_prediction(reference):
    df = dataset.load(reference)
    assert len(df) > 0 and (df["round"] == 1).all()
    assert (df["object_id"] >= onpolicy.ID_OFFSET).all() and (df["object_id"] < 2 * onpolicy.ID_OFFSET).all()
    for _, d in df.groupby("object_id"):
        top = d[d["policy"] == "top"].sort_values("rank")
        assert list(top["rank"]) == list(range(len(top))) and len(top) <= 2
        assert np.all(np.diff(top["predicted"].to_numpy()) <= 1e-9)  # best first
        explore = d[d["policy"] == "explore"]
        if len(explore) and len(top):
            assert explore["predicted"].max() <= top["predicted"].iloc[0] + 1e-9
    assert {"success", "Q", "failure", "canonical", "phi", "dphi"} <= set(df.columns)


def test_round_is_reproducible_whatever_the_workers(reference, checkpoint, tmp_path):
    onpolicy.generate_round(_cfg(checkpoint), tmp_path / "again", progress=False)
    pd.testing.assert_frame_equal(_rows(reference), _rows(tmp_path / "again"))
    onpolicy.generate_round(_cfg(checkpoint), tmp_path / "two", n_workers=2, progress=False)
    pd.testing.assert_frame_equal(_rows(reference), _rows(tmp_path / "two"))


def test_another_model_is_another_round(checkpoint, tmp_path):
    a = _cfg(checkpoint)
    other = tmp_path / "other.pt"
    torch.manual_seed(1)
    checkpoints.save_checkpoint(other, nets.DGQNN(), schedule.DGQNN_TABLE2)
    assert _cfg(other).hash() != a.hash()
    assert _cfg(checkpoint, round_index=2).hash() != a.hash()
    assert a.policy["dgqnn_sha256"] == io.file_sha256(checkpoint)


def test_bad_round_configs(checkpoint, tmp_path):
    with pytest.raises(ValueError, match="numbered from 1"):
        _cfg(checkpoint, round_index=0)
    with pytest.raises(ValueError, match="n_top"):
        _cfg(checkpoint, n_top=4)
    with pytest.raises(FileNotFoundError, match="checkpoint"):
        _cfg(tmp_path / "missing.pt")
    with pytest.raises(ValueError, match="policy"):
        onpolicy.generate_round(dataset.GenConfig(kind="grasp", n_objects=1), tmp_path / "x")


@pytest.fixture(scope="module")
def elite_round(checkpoint, tmp_path_factory):
    out = tmp_path_factory.mktemp("round") / "elite"
    onpolicy.generate_round(_cfg(checkpoint, explore="elite", n_elite=5), out, progress=False)
    return out


def test_elite_exploration_keeps_the_top_grasps_and_explores_near_them(reference, elite_round, checkpoint):
    """``explore = "elite"`` executes the same top candidates as ``uniform`` (the same candidates,
    scores and grasp streams) and replaces only the explored grasps, as many as before."""
    uni, eli = _rows(reference), _rows(elite_round)
    assert set(uni["object_id"]) == set(eli["object_id"])
    top_u = uni[uni["policy"] == "top"].reset_index(drop=True)
    top_e = eli[eli["policy"] == "top"].reset_index(drop=True)
    pd.testing.assert_frame_equal(top_u, top_e)
    for oid, d in eli.groupby("object_id"):
        assert len(d) == len(uni[uni["object_id"] == oid])  # as many grasps per object
        explore = d[d["policy"] == "explore"]
        assert list(explore["rank"]) == list(range(len(explore)))
    assert not uni[uni["policy"] == "explore"][["x", "y", "z"]].reset_index(drop=True).equals(
        eli[eli["policy"] == "explore"][["x", "y", "z"]].reset_index(drop=True))
    assert _cfg(checkpoint, explore="elite").hash() != _cfg(checkpoint).hash()
    assert _cfg(checkpoint, explore="elite", n_elite=5).hash() != _cfg(checkpoint, explore="elite").hash()


def test_elite_round_is_reproducible_whatever_the_workers(elite_round, checkpoint, tmp_path):
    onpolicy.generate_round(_cfg(checkpoint, explore="elite", n_elite=5), tmp_path / "two", n_workers=2,
                            progress=False)
    pd.testing.assert_frame_equal(_rows(elite_round), _rows(tmp_path / "two"))


def test_bad_exploration_configs(checkpoint):
    with pytest.raises(ValueError, match="explore must be one of uniform, elite"):
        _cfg(checkpoint, explore="greedy")
    with pytest.raises(ValueError, match="n_elite"):
        _cfg(checkpoint, explore="elite", n_elite=1)


def test_first_choice_sentence_gives_each_round_with_its_interval():
    rounds = {"round": [1, 2, 3], "first_choice_n": [100, 100, 100], "first_choice_successes": [40, 55, 80]}
    text = onpolicy.first_choice_sentence(rounds)
    assert "round 1 40.0 % [30.9, 49.8] % (n = 100)" in text and "round 3 80.0 %" in text
    assert text.endswith("above the first round's interval")
    same = dict(rounds, first_choice_successes=[40, 42, 45])
    assert onpolicy.first_choice_sentence(same).endswith("do not separate at this n")
    worse = dict(rounds, first_choice_successes=[80, 60, 40])
    assert onpolicy.first_choice_sentence(worse).endswith("below the first round's interval")
    assert onpolicy.first_choice_sentence({}) == "" and onpolicy.first_choice_sentence(None) == ""
