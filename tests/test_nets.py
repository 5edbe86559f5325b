import numpy as np
import pytest
import torch

from dyngrasp.learn import nets, training
from dyngrasp.learn import checkpoints
from dyngrasp.learn import schedule
from dyngrasp.learn import scores
from dyngrasp.learn.schedule import TrainConfig


def test_parameter_counts():
    assert abs(nets.n_parameters(nets.DGQNN()) - 60_000) <= 0.2 * 60_000
    assert 20_000 < nets.n_parameters(nets.GSNN()) < 120_000


def test_shapes_and_predict():
    g, d = nets.GSNN(), nets.DGQNN()
    x = np.full((5, 24, 32), 0.5, np.float32)
    assert g(torch.as_tensor(x)).shape == (5, 3)
    p = g.predict(x)
    assert p.shape == (5, 3) and np.allclose(p.sum(1), 1, atol=1e-6)
    q = d.predict(x, np.zeros((5, 7)), np.zeros(5, int))
    assert q.shape == (5,) and np.all((q >= 0) & (q <= 1))
    # one image, many actions: same as repeating the image
    acts = np.random.default_rng(0).normal(size=(7, 7))
    a = d.predict(x[0], acts, 2)
    b = d.predict(np.repeat(x[:1], 7, 0), acts, np.full(7, 2))
    np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6)
    with pytest.raises(ValueError, match="24, 32"):
        g.predict(np.zeros((2, 32, 24)))
    with pytest.raises(ValueError, match="actions must have shape"):
        d.predict(x, np.zeros((5, 6)), np.zeros(5, int))


def _toy_gesture(n, rng):
    """Three separable image classes: a blob on the left, on the right, or none."""
    x = np.full((n, 24, 32), 0.5, np.float32)
    y = rng.integers(0, 3, n)
    for i, c in enumerate(y):
        r = rng.integers(4, 20)
        if c == 1:
            x[i, r - 3:r + 3, 4:12] = 0.45
        elif c == 2:
            x[i, r - 3:r + 3, 20:28] = 0.45
    return x, y


def test_gsnn_learns_separable_toy_problem():
    rng = np.random.default_rng(0)
    x, y = _toy_gesture(600, rng)
    xt, yt = _toy_gesture(200, rng)
    cfg = schedule.TrainConfig(lr=0.01, batch_size=32, epochs=8, momentum=0.9, seed=1)
    m = checkpoints.new_model("GSNN", cfg)  # seeded initialisation: no flaky runs
    m.set_normalisation(x)
    hist = training.train(m, {"train": (x,), "val": (xt,)}, {"train": y, "val": yt}, cfg)
    assert hist["train_loss"].iloc[-1] < 0.5 * hist["train_loss"].iloc[0]
    assert (m.predict(xt).argmax(1) == yt).mean() > 0.9


def _toy_grasps(n, rng, label_noise=0.0):
    """Flat images, random actions and gestures; success depends on the action (plus noise)."""
    x = np.full((n, 24, 32), 0.5, np.float32) + rng.normal(0, 1e-3, (n, 24, 32)).astype(np.float32)
    a = rng.uniform(-1, 1, (n, 7)).astype(np.float32)
    g = rng.integers(0, 3, n)
    score = a[:, 0] + 0.5 * a[:, 6]
    if label_noise:
        score = score + rng.normal(0, label_noise, n)
    return x, a, g, (score > 0).astype(int)


def test_dgqnn_learns_separable_toy_problem():
    x, a, g, y = _toy_grasps(1500, np.random.default_rng(0))
    cfg = schedule.TrainConfig(lr=0.02, batch_size=50, epochs=8, momentum=0.9, seed=1)
    m = checkpoints.new_model("DGQNN", cfg)
    m.set_normalisation(x[:1200], a[:1200])
    hist = training.train(m, {"train": (x[:1200], a[:1200], g[:1200]), "val": (x[1200:], a[1200:], g[1200:])},
                          {"train": y[:1200], "val": y[1200:]}, cfg)
    assert hist["train_loss"].iloc[-1] < hist["train_loss"].iloc[0]
    p = m.predict(x[1200:], a[1200:], g[1200:])
    assert ((p > 0.5) == y[1200:]).mean() > 0.85
    assert scores.roc_auc(p, y[1200:]) > 0.9


def test_training_is_deterministic():
    rng = np.random.default_rng(0)
    x, y = _toy_gesture(200, rng)
    cfg = schedule.TrainConfig(lr=0.05, batch_size=32, epochs=2, momentum=0.9, seed=3)
    states = []
    for _ in range(2):
        m = checkpoints.new_model("GSNN", cfg)
        m.set_normalisation(x)
        training.train(m, {"train": (x,)}, {"train": y}, cfg)
        states.append(m.state_dict())
    for k in states[0]:
        assert torch.equal(states[0][k], states[1][k]), k


def test_checkpoint_round_trip(tmp_path):
    m = nets.DGQNN()
    m.set_normalisation(np.full((4, 24, 32), 0.48, np.float32), np.random.default_rng(0).normal(size=(4, 7)))
    path = checkpoints.save_checkpoint(tmp_path / "d.pt", m, schedule.DGQNN_TABLE2, {"note": "x"})
    m2, payload = checkpoints.load_checkpoint(path, "DGQNN")
    for k, v in m.state_dict().items():
        assert torch.equal(v, m2.state_dict()[k])
    assert payload["extra"]["note"] == "x" and payload["train_config"]["lr"] == 0.0001
    x = np.full((3, 24, 32), 0.49, np.float32)
    np.testing.assert_allclose(m.predict(x, np.zeros((3, 7)), np.zeros(3, int)),
                               m2.predict(x, np.zeros((3, 7)), np.zeros(3, int)))


def test_bad_checkpoints(tmp_path):
    with pytest.raises(FileNotFoundError):
        checkpoints.load_checkpoint(tmp_path / "none.pt")
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(checkpoints.CheckpointError, match="junk.pt"):
        checkpoints.load_checkpoint(junk)
    path = checkpoints.save_checkpoint(tmp_path / "g.pt", nets.GSNN(), schedule.GSNN_TABLE2)
    with pytest.raises(checkpoints.CheckpointError, match="holds a GSNN, expected a DGQNN"):
        checkpoints.load_checkpoint(path, "DGQNN")
    payload = torch.load(path, weights_only=True)
    payload["state_dict"]["classifier.1.weight"] = torch.zeros(3, 3)
    torch.save(payload, tmp_path / "bad.pt")
    with pytest.raises(checkpoints.CheckpointError, match="do not match"):
        checkpoints.load_checkpoint(tmp_path / "bad.pt")


def test_split_by_object():
    ids = np.repeat(np.arange(50), 10)
    s = training.split_by_object(ids, (0.8, 0.1, 0.1), seed=4)
    sets = {k: set(ids[v]) for k, v in s.items()}
    assert not (sets["train"] & sets["val"]) and not (sets["train"] & sets["test"]) and not (sets["val"] & sets["test"])
    assert sum(len(v) for v in s.values()) == len(ids)
    assert len(sets["train"]) == 40
    s2 = training.split_by_object(ids, (0.8, 0.1, 0.1), seed=4)
    assert all(np.array_equal(s[k], s2[k]) for k in s)
    with pytest.raises(ValueError, match="summing to 1"):
        training.split_by_object(ids, (0.8, 0.3, 0.1))


def test_metrics_known_values():
    y = np.array([0, 0, 1, 1])
    assert scores.roc_auc(np.array([0.1, 0.4, 0.35, 0.8]), y) == pytest.approx(0.75)
    assert scores.roc_auc(np.array([0.1, 0.2, 0.3, 0.4]), y) == 1.0
    assert scores.average_precision(np.array([0.9, 0.1, 0.8, 0.2]), np.array([1, 0, 0, 1])) == pytest.approx((1 + 2 / 3) / 2)
    cal = scores.calibration(np.array([0.05, 0.95, 0.97]), np.array([0, 1, 0]), bins=10)
    assert cal.loc[9, "n"] == 2 and cal.loc[9, "observed"] == 0.5


def test_bad_train_config():
    with pytest.raises(ValueError, match="learning rate"):
        schedule.TrainConfig(lr=0, batch_size=1, epochs=1, momentum=0.5)
    with pytest.raises(ValueError, match="momentum"):
        schedule.TrainConfig(lr=0.1, batch_size=1, epochs=1, momentum=1.5)
    with pytest.raises(ValueError, match="epochs"):
        schedule.TrainConfig(lr=0.1, batch_size=1, epochs=0, momentum=0.5)


def test_schedule_from_params():
    from dyngrasp.config import load_params

    p = load_params()
    cfg = TrainConfig.from_params(p, "dgqnn_paper")
    assert cfg.epochs == p["train"]["dgqnn_paper"]["epochs"]
    p["train"]["dgqnn_paper"]["lr"] = -1
    with pytest.raises(ValueError, match="train.dgqnn_paper.*learning rate"):
        TrainConfig.from_params(p, "dgqnn_paper")
    with pytest.raises(ValueError, match="train.nope"):
        TrainConfig.from_params(p, "nope")


def test_learning_curve_uses_nested_object_subsets_and_more_data_helps():
    x, a, g, y = _toy_grasps(1600, np.random.default_rng(0), label_noise=0.3)
    groups = np.arange(1200) // 4  # 4 grasps per object
    cfg = schedule.TrainConfig(lr=0.02, batch_size=50, epochs=4, momentum=0.9, seed=1)
    inputs = {"train": (x[:1200], a[:1200], g[:1200]), "val": (x[1200:1400], a[1200:1400], g[1200:1400]),
              "test": (x[1400:], a[1400:], g[1400:])}
    targets = {"train": y[:1200], "val": y[1200:1400], "test": y[1400:]}
    lc = training.learning_curve("DGQNN", inputs, targets, groups, cfg, (0.05, 1.0), seed=2, progress=False)
    assert lc["n_train"].tolist() == [60, 1200]  # 15 of 300 objects x 4 grasps, then all
    assert lc["roc_auc"].iloc[1] > lc["roc_auc"].iloc[0] and lc["roc_auc"].iloc[1] > 0.85
    with pytest.raises(ValueError, match="fractions"):
        training.learning_curve("DGQNN", inputs, targets, groups, cfg, (0.0,), progress=False)
    with pytest.raises(ValueError, match="group"):
        training.learning_curve("DGQNN", inputs, targets, groups[:10], cfg, (1.0,), progress=False)


def test_class_weights_balance_the_rare_class():
    y = np.array([0] * 9 + [1])
    none = schedule.TrainConfig(lr=0.01, batch_size=4, epochs=1, momentum=0.0)
    assert training.class_weights(y, none) is None
    w = training.class_weights(y, schedule.TrainConfig(lr=0.01, batch_size=4, epochs=1, momentum=0.0,
                                                       class_weight="balanced"))
    np.testing.assert_allclose(w.numpy(), [10 / 18, 5.0], rtol=1e-6)
    # the weighted loss of all-failure predictions is larger than the unweighted one
    logits = torch.tensor([[2.0, -2.0]] * 10)
    yt = torch.as_tensor(y)
    assert torch.nn.functional.cross_entropy(logits, yt, weight=w) > torch.nn.functional.cross_entropy(logits, yt)


@pytest.mark.parametrize("kw, message", [({"view_cell_m": 0.005}, "view_cell_m"), ({"class_weight": "odd"}, "class_weight"),
                                         ({"members": 0}, "members"), ({"kappa": -1.0}, "kappa")])
def test_bad_new_training_options(kw, message):
    with pytest.raises(ValueError, match=message):
        schedule.TrainConfig(lr=0.01, batch_size=4, epochs=1, momentum=0.0, **kw)


def test_ensemble_trains_saves_and_scores_by_lower_bound(tmp_path):
    x, a, g, y = _toy_grasps(600, np.random.default_rng(0))
    cfg = schedule.TrainConfig(lr=0.02, batch_size=50, epochs=3, momentum=0.9, seed=1, members=2, kappa=0.5,
                               view_cell_m=0.004, class_weight="balanced")
    inputs = {"train": (x[:500], a[:500], g[:500]), "val": (x[500:], a[500:], g[500:])}
    ens, hist = training.train_dgqnn(inputs, {"train": y[:500], "val": y[500:]}, cfg, progress=False)
    assert isinstance(ens, nets.DGQNNEnsemble) and len(ens.members) == 2 and ens.view == 0.004
    assert sorted(hist["member"].unique()) == [0, 1]
    # member m is the single network seeded seed + m
    single, _ = training.train_dgqnn(inputs, {"train": y[:500], "val": y[500:]},
                                     schedule.TrainConfig(**{**cfg.__dict__, "members": 1}), progress=False)
    for k, v in single.state_dict().items():
        assert torch.equal(v, ens.members[0].state_dict()[k]), k
    p = ens.member_probs(x[500:], a[500:], g[500:])
    np.testing.assert_allclose(ens.predict(x[500:], a[500:], g[500:]), p.mean(0) - 0.5 * p.std(0), rtol=1e-6)
    path = checkpoints.save_checkpoint(tmp_path / "e.pt", ens, cfg)
    back, payload = checkpoints.load_checkpoint(path)
    assert payload["arch"] == "DGQNNEnsemble" and payload["init"] == {"n_members": 2}
    assert back.view == 0.004 and float(back.kappa) == 0.5
    np.testing.assert_allclose(back.predict(x[500:], a[500:], g[500:]), ens.predict(x[500:], a[500:], g[500:]))


def test_view_is_saved_with_the_weights(tmp_path):
    m = nets.GSNN(view_cell_m=0.006)
    path = checkpoints.save_checkpoint(tmp_path / "g.pt", m, schedule.GSNN_TABLE2)
    back, _ = checkpoints.load_checkpoint(path, "GSNN")
    assert back.view == 0.006 and nets.GSNN().view == 0.0
    with pytest.raises(ValueError, match="view_cell_m"):
        nets.DGQNN(view_cell_m=0.003)


def test_random_flips_preserve_the_images_up_to_mirroring():
    x = torch.arange(2 * 24 * 32, dtype=torch.float32).reshape(2, 24, 32)
    gen = torch.Generator().manual_seed(0)
    seen = set()
    for _ in range(20):
        y = training.random_flips(x, gen)
        for i in range(2):
            k = [torch.equal(y[i], v) for v in (x[i], x[i].flip(-1), x[i].flip(-2), x[i].flip(-1).flip(-2))]
            assert sum(k) == 1
            seen.add(k.index(True))
    assert seen == {0, 1, 2, 3}
    # a flip-augmented schedule still learns and is deterministic
    rng = np.random.default_rng(0)
    xs, ys = _toy_gesture(200, rng)
    cfg = schedule.TrainConfig(lr=0.05, batch_size=32, epochs=2, momentum=0.9, seed=3, flip_augment=True)
    states = []
    for _ in range(2):
        m = checkpoints.new_model("GSNN", cfg)
        m.set_normalisation(xs)
        training.train(m, {"train": (xs,)}, {"train": ys}, cfg, progress=False)
        states.append(m.state_dict())
    for k in states[0]:
        assert torch.equal(states[0][k], states[1][k]), k


def test_the_paper_method_trains_as_published():
    """The `paper` method's networks are Table 2's schedules on the pooled image, unweighted, one DGQNN, no flips."""
    from dataclasses import replace

    from dyngrasp.config import load_params

    p = load_params()
    for key, table2 in (("gsnn_paper", schedule.GSNN_TABLE2), ("dgqnn_paper", schedule.DGQNN_TABLE2)):
        cfg = TrainConfig.from_params(p, key)
        assert replace(cfg, seed=table2.seed, threads=table2.threads) == table2, key
        assert cfg.view_cell_m == 0.0 and cfg.class_weight == "none" and cfg.members == 1 and not cfg.flip_augment


def test_one_image_is_broadcast_to_many_actions():
    """A DGQNN (or an ensemble) given one image (24, 32) and N actions scores what it scores for the
    image repeated N times (one image pass instead of N); actions of a wrong shape are refused."""
    torch.manual_seed(3)
    rng = np.random.default_rng(3)
    depth = rng.uniform(0.4, 0.6, (24, 32)).astype(np.float32)
    acts = rng.normal(size=(50, 7)).astype(np.float32)
    for net in (nets.DGQNN(), nets.DGQNNEnsemble(3)):
        for g in range(3):
            one = net.predict(depth, acts, g)
            assert one.shape == (50,)
            np.testing.assert_allclose(one, net.predict(np.repeat(depth[None], 50, 0), acts, np.full(50, g)), atol=1e-6)
    with pytest.raises(ValueError, match="actions must have shape"):
        nets.DGQNN().predict(depth, acts[:, :6], 0)
