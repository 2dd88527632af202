"""Do the adaptation baselines (DANN, Deep CORAL, self-training) compute what their papers say,
move the target's features toward the source's, stay seeded, and refuse bad parameters by
name? (Their place in the harness, and that no real label reaches them: test_sim2real.py.)"""

import math

import numpy as np
import pytest
import torch

from brsbench.errors import UserError
from brsbench.models.adaptation import (GradientReversal, PenultimateFeatures, coral_loss,
                                        dann_coefficient, select_pseudo_labels)
from brsbench.models.training import TorchClassifier

KW = dict(module="wdcnn", device="cpu", seed=0)


def test_gradient_reversal_is_the_identity_forward_and_reverses_backward():
    x = torch.randn(5, 7, requires_grad=True)
    layer = GradientReversal(coeff=0.7)
    y = layer(x)
    assert torch.equal(y, x)
    w = torch.randn(5, 7)
    (y * w).sum().backward()
    torch.testing.assert_close(x.grad, -0.7 * w)
    # the same through the domain loss: the features' gradient is the head's, reversed
    x2 = x.detach().clone().requires_grad_(True)
    (x2 * w).sum().backward()
    torch.testing.assert_close(x.grad, -0.7 * x2.grad)


def test_dann_coefficient_follows_ganins_schedule():
    assert dann_coefficient(0.0) == 0.0
    assert dann_coefficient(1.0) == pytest.approx(2 / (1 + math.exp(-10)) - 1)
    assert dann_coefficient(0.25, weight=0.3) == pytest.approx(
        0.3 * (2 / (1 + math.exp(-2.5)) - 1))
    assert dann_coefficient(2.0) == dann_coefficient(1.0)  # progress is clipped to [0, 1]


def test_coral_loss_is_the_papers_formula_and_zero_for_equal_covariances():
    rng = np.random.default_rng(0)
    fs = rng.standard_normal((20, 6))
    ft = rng.standard_normal((31, 6)) @ rng.standard_normal((6, 6))
    d = fs.shape[1]
    want = ((np.cov(fs, rowvar=False) - np.cov(ft, rowvar=False)) ** 2).sum() / (4 * d * d)
    got = coral_loss(torch.from_numpy(fs), torch.from_numpy(ft))
    assert float(got) == pytest.approx(want, rel=1e-10)
    # the same covariance, another mean and another order of rows: no loss
    same = torch.from_numpy(fs[::-1].copy() + 5.0)
    assert float(coral_loss(torch.from_numpy(fs), same)) == pytest.approx(0.0, abs=1e-12)


def test_pseudo_labels_are_the_confident_predictions_class_balanced():
    proba = np.array([[0.95, 0.05], [0.99, 0.01], [0.91, 0.09], [0.50, 0.50],
                      [0.08, 0.92], [0.20, 0.80], [0.97, 0.03]])
    rows, labels = select_pseudo_labels(proba, 0.9)
    # four confident class-0 rows, one class-1 row: each class keeps at most one, its surest
    assert rows.tolist() == [1, 4] and labels.tolist() == [0, 1]
    rows, labels = select_pseudo_labels(proba[[0, 1, 2, 3, 6]], 0.9)  # one class: all of it
    assert rows.tolist() == [0, 1, 2, 4] and labels.tolist() == [0, 0, 0, 0]
    rows, _ = select_pseudo_labels(proba[[0, 1, 2, 3, 6]], 0.9, max_per_class=2)
    assert rows.tolist() == [1, 4]  # the two surest
    assert len(select_pseudo_labels(proba, 0.999)[0]) == 0
    # every chosen row is at or above the threshold and labelled by its argmax
    for thr in (0.5, 0.8, 0.9, 0.95):
        rows, labels = select_pseudo_labels(proba, thr)
        assert (proba[rows].max(axis=1) >= thr).all()
        assert (labels == proba[rows].argmax(axis=1)).all()


def _arrays(seed=0, n=64, n_target=48):
    rng = np.random.default_rng(seed)
    X = rng.standard_normal((n, 1, 2048)).astype(np.float32)
    y = np.r_[np.zeros(n // 2), np.ones(n // 2)].astype(int)
    X[y == 1, 0, ::128] += 6.0
    T = (1.8 * rng.standard_normal((n_target, 1, 2048)) + 0.5).astype(np.float32)
    T[: n_target // 2, 0, ::128] += 9.0
    return X, y, T


def test_self_training_labels_only_by_the_source_models_own_confident_predictions():
    X, y, T = _arrays(n=32, n_target=24)
    common = dict(KW, epochs=2, batch_size=16, input_scale="window")
    source = TorchClassifier(**common).fit(X, y, X[::4], y[::4])
    for thr in (0.5, 0.6):
        est = TorchClassifier(**common, adaptation="self_training", self_training_rounds=1,
                              self_training_epochs=1, self_training_threshold=thr)
        est.fit(X, y, X[::4], y[::4], X_target=T)
        # the first round's pseudo-labels are those of the source model alone (the same
        # training, same seed), chosen from its probabilities on the target windows
        want_rows, want_labels = select_pseudo_labels(source.predict_proba(T), thr)
        rows, labels = est.pseudo_labels_[0]
        assert rows.tolist() == want_rows.tolist() and labels.tolist() == want_labels.tolist()
        assert est.self_training_[0]["pseudo_labelled"] == len(rows)
        if len(rows):  # two classes: at 0.5 every window is confident in one
            assert est.history_[-1]["round"] == 0  # and it trained on them
        assert len(rows) > 0 or thr > 0.5


def _toy(seed, n, shift):
    """Two classes (impulses every 128 samples or none) in white noise; the target adds a
    strong sinusoid and a random offset per window and is 1.8 times louder."""
    rng = np.random.default_rng(seed)
    y = np.r_[np.zeros(n // 2), np.ones(n // 2)].astype(int)
    x = rng.standard_normal((n, 1, 2048))
    x[y == 1, 0, ::128] += 6.0 * rng.uniform(0.7, 1.3, (int(y.sum()), 1))
    if shift:
        x[:, 0] += 2.5 * np.sin(2 * np.pi * np.arange(2048) / 37.0)[None]
        x[:, 0] += 0.5 * rng.standard_normal((n, 1))
        x *= 1.8
    return x.astype(np.float32), y


def _features(est, X):
    hook = PenultimateFeatures(est.net_, len(est.classes_), "coral")
    with torch.no_grad():
        est.net_(torch.from_numpy(est._inputs(X)))
    out = hook.value.clone()
    hook.remove()
    return out


def test_dann_and_coral_move_the_target_features_toward_the_source():
    """On a toy shift, against the same training without adaptation: CORAL lowers the CORAL
    distance of the penultimate features, DANN the gap of their means (in units of their
    spread): here by 34 and 5 times at one thread (over other data seeds 2.2-25 and 2.9-5.8
    times), asserted at 2."""
    S, ys = _toy(0, 128, False)
    V, yv = _toy(1, 32, False)
    T, _ = _toy(2, 96, True)
    common = dict(KW, epochs=4, batch_size=32, patience=None)

    def distances(**kw):
        est = TorchClassifier(**common, **kw).fit(S, ys, V, yv, X_target=T)
        fs, ft = _features(est, S), _features(est, T)
        gap = ((fs.mean(0) - ft.mean(0)) ** 2).sum() / (fs.var(0).sum() + ft.var(0).sum())
        return float(coral_loss(fs, ft)), float(gap)

    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # the numbers above at one thread; seeded, so the same each run
    try:
        none = distances()
        coral = distances(adaptation="coral", coral_weight=10.0)
        dann = distances(adaptation="dann", dann_weight=1.0)
    finally:
        torch.set_num_threads(threads)
    assert coral[0] < none[0] / 2, (none, coral)
    assert dann[1] < none[1] / 2, (none, dann)


@pytest.mark.parametrize("adaptation", ["dann", "coral", "self_training"])
def test_each_adaptation_is_seeded_and_declares_target_windows(adaptation):
    X, y, T = _arrays(1, n=32, n_target=24)
    kw = dict(KW, epochs=1, max_steps=2, adaptation=adaptation, self_training_threshold=0.5,
              self_training_epochs=1)
    assert "target_windows" in TorchClassifier(**kw).brsbench_inputs
    a = TorchClassifier(**kw).fit(X, y, X[::4], y[::4], X_target=T)
    b = TorchClassifier(**kw).fit(X, y, X[::4], y[::4], X_target=T)
    c = TorchClassifier(**dict(kw, seed=1)).fit(X, y, X[::4], y[::4], X_target=T)
    assert np.array_equal(a.predict_proba(T), b.predict_proba(T))
    assert not np.array_equal(a.predict_proba(T), c.predict_proba(T))
    assert a.n_target_windows_ == len(T)
    # without target windows (a split of one dataset) it trains as adaptation=none
    plain = TorchClassifier(**dict(KW, epochs=1, max_steps=2)).fit(X, y, X[::4], y[::4])
    alone = TorchClassifier(**kw).fit(X, y, X[::4], y[::4])
    assert np.array_equal(plain.predict_proba(T), alone.predict_proba(T))


def test_adabn_true_is_adaptation_adabn():
    X, y, T = _arrays(2, n=32, n_target=24)
    kw = dict(KW, epochs=1, max_steps=2)
    a = TorchClassifier(**kw, adabn=True).fit(X, y, X_target=T)
    b = TorchClassifier(**kw, adaptation="adabn").fit(X, y, X_target=T)
    assert np.array_equal(a.predict_proba(T), b.predict_proba(T))
    assert TorchClassifier(adabn=True).brsbench_inputs == \
        TorchClassifier(adaptation="adabn").brsbench_inputs
    assert "target_windows" not in TorchClassifier().brsbench_inputs


@pytest.mark.parametrize("params, match", [
    ({"adaptation": "mmd"}, r"adaptation must be one of .*'dann'.*got 'mmd'.*wdcnn_dann"),
    ({"adabn": True, "adaptation": "coral"}, r"adabn must be false with adaptation='coral'"),
    ({"dann_weight": -1.0}, r"dann_weight must be a number >= 0, got -1.0"),
    ({"coral_weight": "big"}, r"coral_weight must be a number >= 0, got 'big'"),
    ({"self_training_threshold": 1.5}, r"self_training_threshold must be a probability"),
    ({"self_training_threshold": 0}, r"self_training_threshold must be a probability"),
    ({"self_training_rounds": 0}, r"self_training_rounds must be a whole number >= 1"),
    ({"self_training_epochs": 2.5}, r"self_training_epochs must be a whole number >= 1"),
    ({"self_training_max_per_class": 0}, r"self_training_max_per_class must be .* or null"),
])
def test_bad_adaptation_parameters_are_refused_by_name(params, match):
    X, y, T = _arrays(3, n=8, n_target=4)
    with pytest.raises(UserError, match=match):
        TorchClassifier(**KW, epochs=1, max_steps=1, **params).fit(X, y, X_target=T)


def test_a_network_without_a_final_linear_layer_is_refused_for_feature_adaptation():
    class NoLinear(torch.nn.Module):
        def __init__(self, n_channels, n_classes, n_timepoints):
            super().__init__()
            self.conv = torch.nn.Conv1d(n_channels, n_classes, 9, stride=8)
            self.pool = torch.nn.AdaptiveAvgPool1d(1)

        def forward(self, x):
            return self.pool(self.conv(x)).flatten(1)

    X, y, T = _arrays(4, n=8, n_target=4)
    with pytest.raises(UserError, match=r"adaptation='coral' reads the input of the "
                                        r"network's last linear layer.*adaptation=adabn"):
        TorchClassifier(module=NoLinear, device="cpu", epochs=1, max_steps=1,
                        adaptation="coral").fit(X, y, X_target=T)


def test_a_model_saved_before_adaptation_existed_loads_as_it_was():
    X, y, T = _arrays(5, n=16, n_target=8)
    est = TorchClassifier(**KW, epochs=1, max_steps=1, adabn=True).fit(X, y, X_target=T)
    desc, state = est.export_state()
    assert desc["params"]["adaptation"] == "none" and desc["params"]["adabn"] is True
    for key in [k for k in desc["params"] if "adaptation" in k or k.startswith(
            ("dann_", "coral_", "self_training_"))]:
        del desc["params"][key]  # as a model.json of before these parameters
    back = TorchClassifier.from_state(desc, state)
    assert back._method() == "adabn" and "target_windows" in back.brsbench_inputs
    np.testing.assert_array_equal(back.predict_proba(T), est.predict_proba(T))


def test_a_self_training_round_is_kept_only_where_it_beats_the_validation_so_far(monkeypatch):
    """A round whose best epoch scores below the synthetic validation the network already has
    is undone (the network, its best epoch and score as before); a better one is kept."""
    X, y, T = _arrays(n=32, n_target=24)
    common = dict(KW, epochs=2, batch_size=16, input_scale="window", adaptation="self_training",
                  self_training_rounds=1, self_training_epochs=1, self_training_threshold=0.5)
    source = TorchClassifier(**{**common, "adaptation": "none"}).fit(X, y, X[::4], y[::4])
    real_epochs = TorchClassifier._epochs

    def rounds_score(value):
        def epochs(self, net, opt, sched, Xt, yt, n, patience, run, adapt=None, tag=None):
            got = real_epochs(self, net, opt, sched, Xt, yt, n, patience, run, adapt, tag)
            if tag is not None:  # a self-training round: its score as asked
                got["best"] = value
            return got
        return epochs

    monkeypatch.setattr(TorchClassifier, "_epochs", rounds_score(-np.inf))
    worse = TorchClassifier(**common).fit(X, y, X[::4], y[::4], X_target=T)
    assert worse.self_training_[0]["kept"] is False
    assert worse.best_epoch_ == source.best_epoch_
    np.testing.assert_array_equal(worse.predict_proba(T), source.predict_proba(T))
    monkeypatch.setattr(TorchClassifier, "_epochs", rounds_score(np.inf))
    better = TorchClassifier(**common).fit(X, y, X[::4], y[::4], X_target=T)
    assert better.self_training_[0]["kept"] is True
    assert not np.array_equal(better.predict_proba(T), source.predict_proba(T))
