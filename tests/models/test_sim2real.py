"""The sim-to-real track: models saved, loaded and applied elsewhere; split=sim2real never
trains on a real window; its controls on constructed cases with known answers; per-recording
normalisation and AdaBN."""

import json
import os

import numpy as np
import pytest
from sklearn.base import BaseEstimator, ClassifierMixin

from brsbench.errors import UserError
from brsbench.models import benchmark
from brsbench.models.classical import make_logreg, make_random_forest
from brsbench.models.persist import load_model, model_dir_of, predict_dataset
from brsbench.models.sim2real import normalize_by_recording, per_recording
from brsbench.models.training import TorchClassifier
from tinyset import real_recordings as _real

FS = 12000.0
W = 2048


@pytest.fixture(scope="module")
def synth(tmp_path_factory):
    from tinyset import rig

    return rig(tmp_path_factory.mktemp("s2r") / "synth")


class Spy(ClassifierMixin, BaseEstimator):
    """Records every window it is fitted on and asked about; predicts the majority."""

    brsbench_inputs = frozenset({"validation"})

    seen_fit: list = []
    seen_predict: list = []

    def fit(self, X, y, X_val=None, y_val=None):
        Spy.seen_fit.append(np.asarray(X))
        if X_val is not None:
            Spy.seen_fit.append(np.asarray(X_val))
        self.classes_ = np.unique(y)
        return self

    def predict_proba(self, X):
        Spy.seen_predict.append(np.asarray(X))
        return np.tile(np.eye(len(self.classes_))[-1], (len(X), 1))


def test_sim2real_never_trains_or_validates_on_a_real_window(synth, tmp_path):
    real = _real(tmp_path, [("healthy", 1.0), ("ball", 1.0), ("outer_race", 1.0)], value=123.0)
    Spy.seen_fit.clear()
    Spy.seen_predict.clear()
    rec = benchmark.run("spy", Spy(), data_dir=synth, results_dir=str(tmp_path / "r"),
                        task="detect", split="sim2real", seed=0,
                        split_kwargs={"test_dir": real, "fractions": (0.8, 0.2, 0.0)})
    fitted = np.concatenate(Spy.seen_fit)
    assert len(fitted) == rec["n_train"] + rec["n_val"] > 0
    assert np.abs(fitted - 123.0).min() > 1.0  # no real window (all near 123) among them
    # asked about: the real test windows, and (for the rig-shift score a user reads, the
    # corrections' offsets) the synthetic validation windows
    asked = np.concatenate(Spy.seen_predict)
    real_rows = np.abs(asked - 123.0).max(axis=(1, 2)) < 0.01
    assert real_rows.sum() == rec["n_test"] == 16
    assert (~real_rows).sum() == rec["n_val"] == rec["sim2real"]["validation"]["windows"]
    assert rec["n_test_excluded"] == 8  # the outer-race recording is kept out
    assert rec["test_dataset"]["name"] == "recordings"


class TakesTargetWindows(ClassifierMixin, BaseEstimator):
    """A model of a kind the harness has no branch for (as DANN, Deep CORAL, self-training
    will be): it declares that its fit takes the target's unlabelled windows, and records
    every keyword its fit is given."""

    brsbench_inputs = frozenset({"target_windows"})
    seen: list = []

    def fit(self, X, y, X_target=None, **kw):
        TakesTargetWindows.seen.append({"X": np.asarray(X), "X_target": X_target, **kw})
        self.classes_ = np.unique(y)
        return self

    def predict_proba(self, X):
        return np.tile(np.eye(len(self.classes_))[-1], (len(X), 1))


def test_a_model_declaring_target_windows_gets_them_and_never_their_labels(synth, tmp_path):
    real = _real(tmp_path, [("healthy", 1.0), ("ball", 1.0), ("outer_race", 1.0)], value=123.0)
    TakesTargetWindows.seen.clear()
    rec = benchmark.run("adapts", TakesTargetWindows(), data_dir=synth,
                        results_dir=str(tmp_path / "r"), task="detect", split="sim2real",
                        seed=0, split_kwargs={"test_dir": real})
    # the run's fit, then its copy adapted to the validation windows (split.validate_adapted)
    call, copy = TakesTargetWindows.seen
    assert set(call) == set(copy) == {"X", "X_target"}  # no y_target, no labels of any kind
    np.testing.assert_array_equal(copy["X"], call["X"])
    assert len(copy["X_target"]) == rec["n_val"] and np.abs(copy["X_target"] - 123.0).min() > 1
    target = np.asarray(call["X_target"])
    # every window of the import, the outer-race recording the detect task leaves out too:
    # which windows a task scores is chosen by their labels, which an adapter sees never is
    assert rec["n_test"] == 16 and rec["n_test_excluded"] == 8
    np.testing.assert_array_equal(target, benchmark.inputs(real, "none"))
    assert len(target) == rec["sim2real"]["n_target"] == 24
    assert rec["sim2real"]["target_scope"] == "import"
    # a model that adapts to nothing says no scope: its record reads as before 0db16a2
    plain = benchmark.run("logreg", make_logreg(sample_rate_hz=FS), data_dir=synth,
                          results_dir=str(tmp_path / "p"), task="detect", split="sim2real",
                          seed=0, split_kwargs={"test_dir": real})
    assert "target_scope" not in plain["sim2real"]
    assert np.abs(call["X"] - 123.0).min() > 1.0  # the training windows stay synthetic
    # a split of one dataset has no other domain: the model is refused, not trained blind
    TakesTargetWindows.seen.clear()
    with pytest.raises(UserError, match="split must be sim2real for model 'adapts'"):
        benchmark.run("adapts", TakesTargetWindows(), data_dir=synth,
                      results_dir=str(tmp_path / "s"), task="detect", split="iid", seed=0)
    assert TakesTargetWindows.seen == [] and not os.path.exists(tmp_path / "s")


def test_an_undeclared_input_name_is_refused(synth, tmp_path):
    class Odd(TakesTargetWindows):
        brsbench_inputs = frozenset({"target_labels"})

    with pytest.raises(UserError, match="target_labels"):
        benchmark.run("odd", Odd(), data_dir=synth, results_dir=str(tmp_path / "r"),
                      task="detect", split="iid", seed=0)


def test_controls_on_cases_with_known_answers(synth, tmp_path):
    """Synthetic defects are louder than healthy: on a 'real' set whose fault is louder the RMS
    control is perfect; on one whose fault is quieter it is exactly wrong. White noise has
    Gaussian kurtosis in both classes: the kurtosis control cannot separate them."""
    common = dict(data_dir=synth, task="detect", split="sim2real", seed=0)
    loud = _real(tmp_path, [("healthy", 0.01), ("ball", 100.0)], name="loud")
    quiet = _real(tmp_path, [("healthy", 100.0), ("ball", 0.01)], name="quiet")
    r1 = benchmark.run("logreg", make_logreg(sample_rate_hz=FS), results_dir=str(tmp_path / "a"),
                       split_kwargs={"test_dir": loud}, **common)["sim2real"]
    r2 = benchmark.run("logreg", make_logreg(sample_rate_hz=FS), results_dir=str(tmp_path / "b"),
                       split_kwargs={"test_dir": quiet}, **common)["sim2real"]
    assert r1["controls"]["rms"]["balanced_accuracy"] == 1.0
    assert r1["controls"]["rms"]["auroc"] == 1.0
    assert r2["controls"]["rms"]["balanced_accuracy"] == 0.0
    assert abs(r1["controls"]["kurtosis"]["auroc"] - 0.5) < 0.35
    assert "placebo" in r1["controls"]  # logreg reads the envelope lines
    # a model no better than the RMS control on the loud set does not beat its controls
    assert not r1["beats_controls"]
    votes = r1["per_recording"]["recordings"]
    assert [v["windows"] for v in votes] == [8, 8]
    assert [v["true"] for v in votes] == ["healthy", "defective"]
    for v in votes:  # the shares are the windows' predictions, the vote their majority
        assert sum(v["shares"].values()) == pytest.approx(1.0)
        assert v["vote"] == max(v["shares"], key=v["shares"].get)


def test_normalize_recording_removes_the_level_cue(synth, tmp_path):
    loud = _real(tmp_path, [("healthy", 0.01), ("ball", 100.0)], name="loud2")
    rec = benchmark.run("logreg", make_logreg(sample_rate_hz=FS), data_dir=synth,
                        results_dir=str(tmp_path / "n"), task="detect", split="sim2real",
                        seed=0, split_kwargs={"test_dir": loud}, normalize="recording")
    # every recording at unit RMS: the RMS control (1.0 on these windows unnormalised) is
    # left with the windows' own scatter about 1, which says nothing of the class
    rms = rec["sim2real"]["controls"]["rms"]
    assert rms["balanced_accuracy"] < 0.7 and abs(rms["auroc"] - 0.5) < 0.3
    assert rec["normalize"] == "recording"


def test_normalize_by_recording_gives_each_recording_unit_rms():
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.standard_normal((4, 2, 64)) * 5, rng.standard_normal((3, 2, 64))])
    groups = np.array([[0, 0]] * 4 + [[1, 0]] * 3, dtype=float)
    y = normalize_by_recording(x, groups)
    for g in (slice(0, 4), slice(4, 7)):
        np.testing.assert_allclose(np.sqrt((y[g] ** 2).mean(axis=(0, 2))), 1.0, rtol=1e-5)
    # one scale per recording and channel: windows keep their relative levels
    ratio = y[:4] / x[:4]
    np.testing.assert_allclose(ratio, ratio[:1, :, :1] * np.ones_like(ratio), rtol=1e-5)


def test_per_recording_shares_and_votes():
    groups = np.array([0, 0, 0, 1, 1])
    rec = per_recording(groups, np.array([97, 97, 97, 118, 118]), np.array([0, 0, 0, 1, 1]),
                        np.array([0, 1, 0, 0, 0]), ["healthy", "defective"])
    r0, r1 = rec["recordings"]
    assert r0["recording"] == 97 and r0["shares"]["defective"] == pytest.approx(1 / 3)
    assert r0["vote"] == "healthy" and r1["vote"] == "healthy"
    assert rec["vote_accuracy"] == 0.5 and rec["vote_balanced_accuracy"] == 0.5
    # a recording of no known class (a race fault) is listed but not scored
    rec = per_recording(np.array([0, 0, 1, 1]), np.array([97, 97, 130, 130]),
                        np.array([0, 0, -1, -1]), np.array([0, 0, 1, 1]),
                        ["healthy", "defective"])
    assert rec["recordings"][1]["true"] is None and rec["recordings"][1]["vote"] == "defective"
    assert rec["vote_accuracy"] == 1.0


@pytest.mark.parametrize("make", ["random_forest", "logreg", "wdcnn"])
def test_save_load_predict_equals_the_in_memory_model(make, synth, tmp_path):
    est = {"random_forest": lambda: make_random_forest(sample_rate_hz=FS, n_estimators=20),
           "logreg": lambda: make_logreg(sample_rate_hz=FS),
           "wdcnn": lambda: TorchClassifier(module="wdcnn", epochs=1, max_steps=3, seed=0,
                                            device="cpu")}[make]()
    rec = benchmark.run(make, est, data_dir=synth, results_dir=str(tmp_path), task="size",
                        split="iid", seed=0, save_model=True)
    path = rec["model_dir"]
    assert path == model_dir_of(benchmark.result_path(str(tmp_path), "size", "iid", make, 0))
    cols, summary = predict_dataset(path, synth)
    x, labels, _, _ = benchmark.load(synth)
    kw = ({"freqs": np.stack([labels[c] for c in ("fs_hz", "fc_hz", "fb_hz", "bpfo_hz")], 1)}
          if make != "wdcnn" else {})
    import sklearn

    with sklearn.config_context(enable_metadata_routing=True):
        want = est.predict_proba(x, **kw)
    got = np.stack([cols["p_healthy"], cols["p_0.3mm"]], axis=1)
    np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-7)
    loaded, desc = load_model(path)
    assert desc["window"] == W and desc["channels"] == ["acc_y4"] and desc["task"] == "size"
    assert summary["windows"] == len(x) and len(summary["recordings"]) == 10


def test_a_model_refuses_a_dataset_it_was_not_trained_for(synth, tmp_path, tiny_dir):
    rec = benchmark.run("logreg", make_logreg(sample_rate_hz=FS), data_dir=synth,
                        results_dir=str(tmp_path), task="detect", split="iid", seed=0,
                        save_model=True)
    with pytest.raises(ValueError, match=r"25600 Hz.*trained at 12000 Hz.*sample_rate_hz=12000"):
        predict_dataset(rec["model_dir"], tiny_dir)
    with pytest.raises(FileNotFoundError, match="save_model=true"):
        predict_dataset(str(tmp_path / "nothing.json"), synth)


def test_adabn_re_estimates_batch_norm_on_the_target_windows():
    import torch

    rng = np.random.default_rng(0)
    X = rng.standard_normal((64, 1, 2048)).astype(np.float32)
    y = np.r_[np.zeros(32), np.ones(32)].astype(int)
    est = TorchClassifier(module="wdcnn", epochs=1, max_steps=2, seed=0, device="cpu",
                          input_scale="window").fit(X, y)
    target = (3.0 * rng.standard_normal((40, 1, 2048)) + 1.0).astype(np.float32)
    first = next(m for m in est.net_.modules() if isinstance(m, torch.nn.BatchNorm1d))
    before = first.running_mean.clone()
    est.adapt(target)
    # the first batch-norm layer now holds the mean of its inputs over the target windows
    inputs = []
    hook = first.register_forward_hook(lambda m, i, o: inputs.append(i[0].detach()))
    with torch.no_grad():
        est.net_(torch.from_numpy((target - target.mean(-1, keepdims=True))
                                  / (target.std(-1, keepdims=True) + 1e-12)))
    hook.remove()
    want = inputs[0].mean(dim=(0, 2))
    torch.testing.assert_close(first.running_mean, want, rtol=1e-4, atol=1e-5)
    assert not torch.allclose(before, first.running_mean)
    assert not first.training  # back in evaluation mode


def test_adabn_is_a_declared_target_input_applied_at_the_end_of_fit():
    """``adabn=True`` declares ``target_windows``; fit with ``X_target`` equals fit, then
    adapt; without adabn the model declares no target input."""
    import torch

    rng = np.random.default_rng(1)
    X = rng.standard_normal((48, 1, 2048)).astype(np.float32)
    y = np.r_[np.zeros(24), np.ones(24)].astype(int)
    target = (2.0 * rng.standard_normal((30, 1, 2048)) + 0.5).astype(np.float32)
    kw = dict(module="wdcnn", epochs=1, max_steps=2, seed=0, device="cpu")
    assert "target_windows" not in TorchClassifier(**kw).brsbench_inputs
    assert "target_windows" in TorchClassifier(**kw, adabn=True).brsbench_inputs
    a = TorchClassifier(**kw, adabn=True).fit(X, y, X_target=target)
    b = TorchClassifier(**kw, adabn=True).fit(X, y).adapt(target)
    c = TorchClassifier(**kw, adabn=True).fit(X, y)
    def mean(e):
        return next(m for m in e.net_.modules()
                    if isinstance(m, torch.nn.BatchNorm1d)).running_mean

    assert torch.equal(mean(a), mean(b)) and not torch.equal(mean(a), mean(c))


def test_a_saved_torch_model_with_the_old_normalize_key_still_loads():
    rng = np.random.default_rng(2)
    X = rng.standard_normal((32, 1, 2048)).astype(np.float32)
    y = np.r_[np.zeros(16), np.ones(16)].astype(int)
    est = TorchClassifier(module="wdcnn", epochs=1, max_steps=1, seed=0, device="cpu",
                          input_scale="window").fit(X, y)
    desc, state = est.export_state()
    assert desc["params"]["input_scale"] == "window" and "normalize" not in desc["params"]
    desc["params"]["normalize"] = desc["params"].pop("input_scale")  # as saved before
    back = TorchClassifier.from_state(desc, state)
    assert back.input_scale == "window"
    assert np.allclose(back.predict_proba(X), est.predict_proba(X))


def test_rig_shift_validation_and_corrections_reach_the_record(tmp_path):
    """``split.validation=rig_shift`` (the preset's default): the model is validated on the
    rigs toward a corner of the randomised rig space, its score there and the corrected real
    scores are in the record, and the held-out region is said."""
    from brsbench.datasets import write_dataset

    synth = str(tmp_path / "synth")
    write_dataset(out_dir=synth, duration_s=0.7, settle_s=0.05, sample_rate_hz=12000.0,
                  window=2048, channels=["acc_y4"], progress=False,
                  sweep=dict(speed_rpm=[1800.0], defect_mm=[0.0, 0.3], clearance_um=[1.0],
                             replicates=10),
                  rotor=dict(front_bearing="6205", rear_bearing="6205"),
                  measurement=dict(background_rms=0.5),
                  randomize=[{"key": "measurement.background_rms", "low": 0.1, "high": 1.0},
                             {"key": "measurement.gain_db", "low": -3.0, "high": 3.0}])
    real = _real(tmp_path, [("healthy", 1.0), ("ball", 3.0)])
    rec = benchmark.run("rf", make_random_forest(12000.0, n_estimators=20), data_dir=synth,
                        results_dir=str(tmp_path / "r"), task="detect", split="sim2real",
                        seed=0, split_kwargs={"test_dir": real, "fractions": (0.8, 0.2, 0.0),
                                              "validation": "rig_shift"})
    s2r = rec["sim2real"]
    assert s2r["validation"]["scheme"] == "rig_shift"
    assert s2r["validation"]["windows"] == rec["n_val"] > 0
    assert 0.0 <= s2r["validation"]["balanced_accuracy"] <= 1.0
    assert "measurement.background_rms" in rec["held_out"]
    assert set(s2r["corrected"]) == {"val_offsets", "em_prior"}
    for c in s2r["corrected"].values():
        assert 0.0 <= c["balanced_accuracy"] <= 1.0
    # the controls under the same corrections: the RMS and kurtosis thresholds, and the
    # placebo (rf reads the lines), each moved by its own validation windows' offsets
    cc = s2r["controls_corrected"]
    assert set(cc) == {"rms", "kurtosis", "placebo"}
    for name, by in cc.items():
        assert set(by) == {"val_offsets", "em_prior"}
        assert 0.0 <= by["val_offsets"]["balanced_accuracy"] <= 1.0
        assert 0.0 <= by["val_offsets"]["validation_balanced_accuracy"] <= 1.0
    # the offsets are the control's, fitted on the same rig-shift windows: recomputed here
    from brsbench.models.sim2real import (apply_offsets, control_features, control_proba,
                                          fit_controls, fit_offsets)
    from brsbench.models.tasks import balanced_accuracy

    data = benchmark.prepare(benchmark.RunSpec(
        model_name="rf", data_dir=synth, results_dir=str(tmp_path / "r"), task="detect",
        split="sim2real", seed=0, split_kwargs={"test_dir": real, "fractions": (0.8, 0.2, 0.0),
                                                "validation": "rig_shift"}))
    assert len(data.val) == rec["n_val"]
    rule = fit_controls(data.x[data.train], data.y[data.train])["rms"]
    pv = control_proba(rule, control_features(data.x[data.val])["rms"])
    b = fit_offsets(pv, data.y[data.val])
    assert cc["rms"]["val_offsets"]["offsets"] == pytest.approx(list(b))
    assert cc["rms"]["val_offsets"]["validation_balanced_accuracy"] == pytest.approx(
        balanced_accuracy(data.y[data.val], apply_offsets(pv, b).argmax(axis=1)))


def _run_and_validation_fits(calls: list, part: str = "test") -> dict:
    """The run's fit of an adapting model, from its two (``calls``): the second is the copy
    that validates it (``split.validate_adapted``), trained on the same windows and adapted
    to synthetic validation windows (all of them for ``split.target_part=test``, some of
    them for the other parts), never to a real one, and never given a label the run's fit
    was not."""
    call, copy = calls
    assert set(copy) == set(call)
    for k in ("X", "y", "X_val", "y_val"):
        np.testing.assert_array_equal(copy[k], call[k])
    if part == "test":
        np.testing.assert_array_equal(copy["X_target"], call["X_val"])
    else:
        flat = call["X_val"].reshape(len(call["X_val"]), -1)
        assert 2 <= len(copy["X_target"]) < len(flat)
        assert all((flat == row).all(axis=1).any()
                   for row in copy["X_target"].reshape(len(copy["X_target"]), -1))
    return call


class SpyTorch(TorchClassifier):
    """The real TorchClassifier, recording every keyword its fit is given and the windows of
    every later prediction."""

    calls: list = []
    asked: list = []

    def fit(self, X, y, **kw):
        SpyTorch.calls.append({"X": np.asarray(X), "y": np.asarray(y), **kw})
        return super().fit(X, y, **kw)

    def predict_proba(self, X, speed=None):
        SpyTorch.asked.append(np.asarray(X))
        return super().predict_proba(X, speed)


ADAPT = dict(module="wdcnn", epochs=1, max_steps=3, batch_size=8, seed=0, device="cpu",
             self_training_threshold=0.5, self_training_epochs=1, self_training_rounds=1)


@pytest.fixture(scope="module")
def real_pair(tmp_path_factory):
    """Two 'real' sets of the same windows (all near 123), their labels swapped."""
    tmp = tmp_path_factory.mktemp("pair")
    levels = [("healthy", 1.0), ("ball", 1.0)]
    return (_real(tmp, levels, name="ra", value=123.0),
            _real(tmp, levels[::-1], name="rb", value=123.0))


@pytest.mark.parametrize("adaptation", ["dann", "coral", "self_training"])
def test_an_adapting_cnn_sees_the_real_windows_never_their_labels(adaptation, synth,
                                                                  real_pair, tmp_path):
    """Each adaptation gets the real windows (all near 123), trains and validates on the
    synthetic ones alone, and is the same model, epoch for epoch, when the real labels are
    swapped: no real label reaches training, validation or the choice of the epoch. Saved,
    it reloads to the same probabilities."""
    import pyarrow.parquet as pq

    out = []
    for i, test_dir in enumerate(real_pair):
        SpyTorch.calls.clear()
        est = SpyTorch(**ADAPT, adaptation=adaptation)
        rec = benchmark.run(adaptation, est, data_dir=synth, results_dir=str(tmp_path / f"r{i}"),
                            task="detect", split="sim2real", seed=0, save_model=True,
                            split_kwargs={"test_dir": test_dir})
        call = _run_and_validation_fits(SpyTorch.calls)
        assert set(call) == {"X", "y", "X_val", "y_val", "X_target"}  # no target label
        assert np.abs(call["X_target"] - 123.0).max() < 0.01 and len(call["X_target"]) == 16
        assert np.abs(call["X"] - 123.0).min() > 1.0
        assert np.abs(call["X_val"] - 123.0).min() > 1.0
        assert est.n_target_windows_ == 16
        assert rec["sim2real"]["target_part"] == "test" and rec["sim2real"]["n_target"] == 16
        # the run's checkpoint holds the run's weights, not its validating copy's
        import torch

        ckpt = torch.load(str(tmp_path / f"r{i}" / "detect" / "sim2real" / adaptation
                              / "seed0.pt"), weights_only=True)
        own = est.net_.state_dict()
        assert set(ckpt) == set(own)
        assert all(torch.equal(ckpt[k], own[k]) for k in own)
        pred = pq.read_table(os.path.join(os.path.dirname(rec["model_dir"]),
                                          rec["predictions"])).to_pandas()
        out.append((est.history_, pred[["p_healthy", "p_defective"]].to_numpy(),
                    pred["y_true"].to_numpy()))
        loaded, desc = load_model(rec["model_dir"])
        x_real = benchmark.load(test_dir)[0]
        np.testing.assert_array_equal(loaded.predict_proba(x_real), est.predict_proba(x_real))
        assert loaded.adaptation == adaptation
        # the folder names the import it was adapted to
        assert {k: desc["adapted_to"][k] for k in ("path", "part", "windows", "adaptation")} \
            == {"path": test_dir, "part": "test", "windows": 16, "adaptation": adaptation}
    (h0, p0, y0), (h1, p1, y1) = out
    assert h0 == h1 and np.array_equal(p0, p1) and not np.array_equal(y0, y1)


def test_an_adapted_cnn_applied_to_another_import_is_refused_unless_adapted_again(
        synth, real_pair, tmp_path):
    """brsbench-predict holds a saved adapter to the import it was adapted to: AdaBN's whole
    adaptation is its batch-norm statistics, which adabn=true re-estimates on the windows it
    is given; DANN's features are aligned in training, so adabn=true does not adapt it again
    and another import's windows are refused until other_target=true."""

    models = {}
    for adaptation in ("adabn", "dann"):
        rec = benchmark.run(adaptation, TorchClassifier(**ADAPT, adaptation=adaptation),
                            data_dir=synth, results_dir=str(tmp_path / adaptation),
                            task="detect", split="sim2real", seed=0, save_model=True,
                            split_kwargs={"test_dir": real_pair[0]})
        models[adaptation] = rec["model_dir"]
    _, same = predict_dataset(models["adabn"], real_pair[0])
    assert same["adapted_to"]["same_import"] and not same["adapted_to"]["readapted_by_adabn"]
    with pytest.raises(UserError, match=r"data_dir must be the import the model was adapted "
                                        r"to, 'recordings' \(content hash [0-9a-f]{16}, .*ra\).*pass adabn=true"):
        predict_dataset(models["adabn"], real_pair[1])
    _, again = predict_dataset(models["adabn"], real_pair[1], adabn=True)
    assert again["adapted_to"]["readapted_by_adabn"] and not again["adapted_to"]["same_import"]
    _, again_same = predict_dataset(models["adabn"], real_pair[0], adabn=True)
    assert again_same["adapted_to"]["readapted_by_adabn"]  # said wherever it was redone
    for data_dir in real_pair:  # DANN's alignment is not its batch norm: never re-estimated
        with pytest.raises(UserError, match="adabn must be false for a model adapted by dann"):
            predict_dataset(models["dann"], data_dir, adabn=True)
    _, other = predict_dataset(models["dann"], real_pair[1], other_target=True)
    assert not other["adapted_to"]["same_import"]
    assert not other["adapted_to"]["readapted_by_adabn"]


def _indexed_recordings(tmp_path, n_windows=8, window=2048):
    """A 'real' dataset of two recordings (healthy, ball) whose every sample of window k of
    recording r is 100 r + k (plus a tiny noise): each window says where it comes from."""
    import pandas as pd

    from brsbench.datasets.importer import import_recordings

    rng = np.random.default_rng(3)
    rows = []
    for r, cond in enumerate(("healthy", "ball")):
        x = np.repeat(100.0 * (r + 1) + np.arange(n_windows), window)
        np.savez(tmp_path / f"ix{r}.npz", acc=x + 1e-4 * rng.standard_normal(x.size))
        rows.append(dict(path=f"ix{r}.npz", variable="acc", sample_rate_hz=FS, rpm=1800,
                         bearing="6205", condition=cond,
                         defect_mm=0.0 if cond == "healthy" else 0.3))
    pd.DataFrame(rows).to_csv(tmp_path / "ix.csv", index=False)
    import_recordings(source="files", src_dir=str(tmp_path), table=str(tmp_path / "ix.csv"),
                      out_dir=str(tmp_path / "ix"), channel="acc_y4", window=window,
                      progress=False)
    return str(tmp_path / "ix")


def test_target_part_first_half_adapts_on_the_first_half_and_scores_the_second(synth,
                                                                               tmp_path):
    import pyarrow.parquet as pq

    real = _indexed_recordings(tmp_path)
    SpyTorch.calls.clear()
    SpyTorch.asked.clear()
    rec = benchmark.run("half", SpyTorch(**ADAPT, adaptation="coral"), data_dir=synth,
                        results_dir=str(tmp_path / "r"), task="detect", split="sim2real",
                        seed=0, split_kwargs={"test_dir": real, "target_part": "first_half"})
    call = _run_and_validation_fits(SpyTorch.calls, "first_half")
    seen = np.round(call["X_target"][:, 0, :].mean(axis=1)).astype(int)
    assert sorted(seen.tolist()) == [100, 101, 102, 103, 200, 201, 202, 203]
    # the first windows asked about are the test set (then the synthetic validation)
    scored = np.round(SpyTorch.asked[0][:, 0, :].mean(axis=1)).astype(int)
    assert sorted(scored.tolist()) == [104, 105, 106, 107, 204, 205, 206, 207]
    assert rec["n_test"] == 8 and rec["sim2real"]["target_part"] == "first_half"
    assert rec["sim2real"]["n_target"] == 8
    pred = pq.read_table(os.path.join(tmp_path / "r" / "detect" / "sim2real" / "half",
                                      rec["predictions"])).to_pandas()
    assert sorted(pred["window_index"].tolist()) == [4, 4, 5, 5, 6, 6, 7, 7]
    assert [v["windows"] for v in rec["sim2real"]["per_recording"]["recordings"]] == [4, 4]
    # the default adapts to the test windows themselves, and scores them all
    SpyTorch.calls.clear()
    rec = benchmark.run("half", SpyTorch(**ADAPT, adaptation="coral"), data_dir=synth,
                        results_dir=str(tmp_path / "d"), task="detect", split="sim2real",
                        seed=0, split_kwargs={"test_dir": real})
    assert len(SpyTorch.calls[0]["X_target"]) == rec["n_test"] == 16
    assert rec["sim2real"]["target_part"] == "test"


def test_an_adapter_is_refused_where_it_has_nothing_to_adapt_to(synth, tmp_path):
    """An adapter on a split of one dataset, or on a target part of under two windows, would
    train as its source model under its own name: refused by the key, before anything is
    written."""
    with pytest.raises(UserError, match=r"split must be sim2real for model 'dann', got 'iid'"
                                        r".*model=wdcnn"):
        benchmark.run("dann", SpyTorch(**ADAPT, adaptation="dann"), data_dir=synth,
                      results_dir=str(tmp_path / "r"), task="detect", split="iid", seed=0)
    # one window per recording: their first halves hold none
    real = _indexed_recordings(tmp_path, n_windows=1)
    SpyTorch.calls.clear()
    with pytest.raises(UserError, match=r"split.target_part must be a part that holds at "
                                        r"least 2 windows for model 'coral', got 'first_half'"
                                        r"; it holds 0"):
        benchmark.run("coral", SpyTorch(**ADAPT, adaptation="coral"), data_dir=synth,
                      results_dir=str(tmp_path / "r"), task="detect", split="sim2real",
                      seed=0, split_kwargs={"test_dir": real, "target_part": "first_half"})
    assert SpyTorch.calls == [] and not os.path.exists(tmp_path / "r")
    # a model that does not adapt runs there as before
    rec = benchmark.run("lr", make_logreg(), data_dir=synth, results_dir=str(tmp_path / "r"),
                        task="detect", split="sim2real", seed=0,
                        split_kwargs={"test_dir": real, "target_part": "first_half"})
    assert rec["n_test"] == 2


def test_target_part_is_checked_by_its_key(synth, tmp_path):
    real = _real(tmp_path, [("healthy", 1.0), ("ball", 1.0)], name="tp")
    with pytest.raises(UserError, match=r"split.target_part must be one of \['test', "
                                        r"'first_half', 'dir'\], got 'second_half'"):
        benchmark.run("x", Spy(), data_dir=synth, results_dir=str(tmp_path / "r"),
                      task="detect", split="sim2real", seed=0,
                      split_kwargs={"test_dir": real, "target_part": "second_half"})
    with pytest.raises(UserError, match=r"split.target_part must be set only with "
                                        r"split=sim2real"):
        benchmark.run("x", Spy(), data_dir=synth, results_dir=str(tmp_path / "s"),
                      task="detect", split="iid", seed=0,
                      split_kwargs={"target_part": "test"})


def test_first_half_is_by_window_index_within_each_recording():
    labels = {"sim_id": np.array([7, 7, 7, 3, 3, 7, 3, 3, 3]),
              "window_index": np.array([2, 0, 1, 4, 0, 3, 2, 1, 3])}
    got = benchmark.first_half(labels)
    # recording 7: windows 0..3, the first two; recording 3: 0..4 (odd), the first two
    assert got.tolist() == [False, True, True, False, True, False, False, True, False]


def _target_import(tmp_path, name, conditions, value=321.0, fs=FS, window=2048, n_windows=6):
    """A 'real' import of one constant recording (``value`` plus a tiny noise, ``n_windows``
    windows) per condition; an ``unknown`` one has no width."""
    import pandas as pd

    from brsbench.datasets.importer import import_recordings

    rng = np.random.default_rng(11)
    rows = []
    for i, cond in enumerate(conditions):
        np.savez(tmp_path / f"{name}{i}.npz",
                 acc=value + 1e-3 * rng.standard_normal(n_windows * window))
        rows.append(dict(path=f"{name}{i}.npz", variable="acc", sample_rate_hz=fs, rpm=1800,
                         bearing="6205", condition=cond,
                         defect_mm={"healthy": 0.0, "unknown": None}.get(cond, 0.3)))
    pd.DataFrame(rows).to_csv(tmp_path / f"{name}.csv", index=False)
    import_recordings(source="files", src_dir=str(tmp_path), table=str(tmp_path / f"{name}.csv"),
                      out_dir=str(tmp_path / name), channel="acc_y4", window=window,
                      sample_rate_hz=fs, progress=False)
    return str(tmp_path / name)


def test_target_part_dir_adapts_to_another_import_never_its_labels(synth, real_pair, tmp_path):
    """``split.target_part=dir``: the adapting model gets every window of ``split.target_dir``
    (recordings of unknown condition here, all near 321) and nothing of the test set's; the
    run still scores every test window; the record names the target. The same windows
    imported as healthy and ball train the same model epoch for epoch: no target label is
    read."""
    unknown = _target_import(tmp_path, "unk", ["unknown", "unknown"])
    labelled = _target_import(tmp_path, "lab", ["healthy", "ball"])
    out, hashes = [], []
    for i, target in enumerate((unknown, labelled)):
        SpyTorch.calls.clear()
        est = SpyTorch(**ADAPT, adaptation="coral")
        rec = benchmark.run("dir", est, data_dir=synth, results_dir=str(tmp_path / f"r{i}"),
                            task="detect", split="sim2real", seed=0,
                            split_kwargs={"test_dir": real_pair[0], "target_part": "dir",
                                          "target_dir": target})
        call = _run_and_validation_fits(SpyTorch.calls, "dir")
        assert set(call) == {"X", "y", "X_val", "y_val", "X_target"}
        assert np.abs(call["X_target"] - 321.0).max() < 0.01 and len(call["X_target"]) == 12
        assert rec["n_test"] == 16  # every test window scored: none of them adapted to
        s2r = rec["sim2real"]
        assert s2r["target_part"] == "dir" and s2r["n_target"] == 12
        assert s2r["target"]["path"] == target and s2r["target"]["rows"] == 12
        assert s2r["target"]["files_shared_with_test"] == 0
        out.append(est.history_)
        hashes.append(s2r["target"]["content_hash"])
    assert out[0] == out[1] and hashes[0] != hashes[1]
    from brsbench.models import leaderboard

    import re

    md = leaderboard.build(str(tmp_path / "r0"), plots=False)[0]
    h = hashes[0]
    assert ("Adapting models (AdaBN, DANN, CORAL, self-training) saw, unlabelled, every window "
            f"of the import `recordings` (content {h[:12]}, 12 windows; none of its files in "
            "the test set).") in md
    # seeds that adapted to two targets are two results, never one entry
    import shutil

    from brsbench.models.leaderboard import MixedDatasetsError, aggregate, load_results

    mixed = tmp_path / "mixed"
    shutil.copytree(tmp_path / "r0", mixed)
    (rec1,) = [os.path.join(d, f) for d, _, fs in os.walk(tmp_path / "r1") for f in fs
               if re.fullmatch(r"seed\d+\.json", f)]
    with open(rec1) as fh:
        other = json.load(fh)
    other["seed"] = 1
    (seed0,) = [os.path.join(d, f) for d, _, fs in os.walk(mixed) for f in fs
                if f == "seed0.json"]
    with open(os.path.join(os.path.dirname(seed0), "seed1.json"), "w") as fh:
        json.dump(other, fh)
    with pytest.raises(MixedDatasetsError, match=r"adapted to 2 different targets.*"
                                                 r"split.target_part"):
        aggregate(load_results(str(mixed)))
    # a non-adapting model runs beside it, the target counted but never handed to it
    Spy.seen_fit.clear()
    rec = benchmark.run("spy", Spy(), data_dir=synth, results_dir=str(tmp_path / "spy"),
                        task="detect", split="sim2real", seed=0,
                        split_kwargs={"test_dir": real_pair[0], "target_part": "dir",
                                      "target_dir": unknown})
    assert all(np.abs(x - 321.0).min() > 1.0 for x in Spy.seen_fit)
    assert rec["sim2real"]["n_target"] == 12


def test_target_dir_is_checked_by_its_key(synth, real_pair, tmp_path):
    def run(**split):
        benchmark.run("x", Spy(), data_dir=synth, results_dir=str(tmp_path / "r"),
                      task="detect", split="sim2real", seed=0,
                      split_kwargs={"test_dir": real_pair[0], **split})

    with pytest.raises(UserError, match=r"split.target_dir must be the path of a real "
                                        r"dataset, got None.*split.target_dir=<its out_dir>"):
        run(target_part="dir")
    with pytest.raises(UserError, match=r"split.target_dir must be unset with "
                                        r"split.target_part=test.*split.target_part=dir"):
        run(target_dir=real_pair[1])
    with pytest.raises(UserError, match=r"split.target_dir must be a real dataset"):
        run(target_part="dir", target_dir=synth)
    slow = _target_import(tmp_path, "slow", ["unknown"], fs=6000.0)
    with pytest.raises(UserError, match=r"split.target_dir: .* is sampled at 6000 Hz"):
        run(target_part="dir", target_dir=slow)
    with pytest.raises(UserError, match=r"split.target_dir must be set only with "
                                        r"split=sim2real"):
        benchmark.run("x", Spy(), data_dir=synth, results_dir=str(tmp_path / "s"),
                      task="detect", split="iid", seed=0,
                      split_kwargs={"target_dir": real_pair[1]})
    # adapting to the test set's own files is allowed (transductive) and said in the record
    rec = benchmark.run("x", Spy(), data_dir=synth, results_dir=str(tmp_path / "t"),
                        task="detect", split="sim2real", seed=0,
                        split_kwargs={"test_dir": real_pair[0], "target_part": "dir",
                                      "target_dir": real_pair[0]})
    assert rec["sim2real"]["target"]["files_shared_with_test"] == 2
    assert rec["sim2real"]["target"]["same_as_test"] is True
    from brsbench.models import leaderboard

    md = leaderboard.build(str(tmp_path / "t"), plots=False)[0]
    assert "saw, unlabelled, the test windows themselves, as split.target_dir `" in md
    # a copy of the test set whose manifest lists no source is still the test set
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(real_pair[0], copy)
    man = json.loads((copy / "manifest.json").read_text())
    man["sources"] = []
    (copy / "manifest.json").write_text(json.dumps(man))
    rec = benchmark.run("x", Spy(), data_dir=synth, results_dir=str(tmp_path / "c"),
                        task="detect", split="sim2real", seed=0,
                        split_kwargs={"test_dir": real_pair[0], "target_part": "dir",
                                      "target_dir": str(copy)})
    assert rec["sim2real"]["target"]["same_as_test"] is True
    assert rec["sim2real"]["target"]["files_shared_with_test"] == 2
    # a damaged list of sources is refused by its key, and so is a target of one window
    damaged = tmp_path / "damaged"  # another folder: a dataset is read once per process
    shutil.copytree(real_pair[0], damaged)
    man["sources"] = [{"file": "x.npz"}]
    (damaged / "manifest.json").write_text(json.dumps(man))
    with pytest.raises(UserError, match=r"split.target_dir=.*sources must be a list of files "
                                        r"with a sha256 each"):
        run(target_part="dir", target_dir=str(damaged))
    one = _target_import(tmp_path, "one", ["unknown"], n_windows=1)
    with pytest.raises(UserError, match=r"split.target_dir must be an import of at least 2 "
                                        r"windows.*it holds 1"):
        run(target_part="dir", target_dir=one)
    # the default: every window of the test import, the test windows among them
    benchmark.run("x", TakesTargetWindows(), data_dir=synth, results_dir=str(tmp_path / "u"),
                  task="detect", split="sim2real", seed=0,
                  split_kwargs={"test_dir": real_pair[0]})
    md = leaderboard.build(str(tmp_path / "u"), plots=False)[0]
    assert ("saw, unlabelled, every window of the test import, whatever its condition, the "
            "test windows among them (transductive).") in md


def test_seeds_adapted_before_and_after_the_whole_import_target_are_not_averaged():
    """An adapter's seed from before 0db16a2 (no target_scope: it saw the windows its task
    scores) and one from after (every window of the import) are two results: refused, with
    the fix (rerun the older seeds); a model that adapts to nothing writes no scope, so its
    old and new seeds average as before."""
    from brsbench.models.leaderboard import MixedDatasetsError, _check_one_target

    old = {"sim2real": {"target_part": "test"}, "_path": "old/seed0.json"}
    new = {"sim2real": {"target_part": "test", "target_scope": "import"},
           "_path": "new/seed1.json"}
    with pytest.raises(MixedDatasetsError, match="rerun the older seeds: before 0db16a2"):
        _check_one_target(("detect", "sim2real", "wdcnn_dann"), [old, new])
    _check_one_target(("detect", "sim2real", "logreg"), [old, dict(old, _path="b")])
