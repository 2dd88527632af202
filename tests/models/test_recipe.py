"""The deep models' recipe options: input representations from the project's spectra module,
class weights, the schedule, checkpoint selection on validation macro-F1, circular shifts."""

import numpy as np
import pytest

from brsbench.analysis.spectra import ENVELOPE_BAND_HZ, envelope
from brsbench.models.training import REPRESENTATIONS, TorchClassifier, represent

FS = 25600.0


def test_representations_keep_the_window_length_and_their_closed_forms():
    n = 2048
    t = np.arange(n) / FS
    carrier = np.sin(2 * np.pi * 5000.0 * t)
    x = ((1.0 + 0.5 * np.cos(2 * np.pi * 200.0 * t)) * carrier)[None, None].astype(np.float32)
    for rep in REPRESENTATIONS:
        assert represent(x, rep, FS).shape == x.shape
    env = represent(x, "envelope", FS)
    np.testing.assert_allclose(env, envelope(x, FS, ENVELOPE_BAND_HZ).astype(np.float32),
                               rtol=1e-5)
    np.testing.assert_allclose(represent(x, "log_envelope", FS), np.log(env), atol=1e-4)
    spec = represent(x, "spectrum", FS)[0, 0]
    df = FS / (2 * n)  # zero-padded to twice the window: n bins from 0 to Nyquist
    assert np.argmax(spec) * df == pytest.approx(5000.0, abs=df)
    es = represent(x, "envelope_spectrum", FS)[0, 0]
    assert np.argmax(es[5:]) * df + 5 * df == pytest.approx(200.0, abs=2 * df)
    with pytest.raises(ValueError, match="representation must be one of"):
        represent(x, "wavelet", FS)
    with pytest.raises(ValueError, match="needs sample_rate_hz"):
        represent(x, "envelope", None)


def _data(n=96, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.standard_normal((n, 1, 2048)).astype(np.float32)
    y = np.r_[np.zeros(n // 4), np.ones(n - n // 4)].astype(int)  # 1:3, imbalanced
    X[y == 1] *= 1.5
    return X, y


@pytest.mark.parametrize("bad, match", [(dict(class_weight="inverse"), "class_weight"),
                                        (dict(schedule="step"), "schedule"),
                                        (dict(select="val_auroc"), "select"),
                                        (dict(input_scale="robust"), "input_scale")])
def test_bad_recipe_options_are_refused(bad, match):
    X, y = _data(16)
    with pytest.raises(ValueError, match=match):
        TorchClassifier(epochs=1, device="cpu", **bad).fit(X, y)


def test_the_kept_epoch_is_the_best_validation_macro_f1_and_the_recipe_repeats():
    X, y = _data()
    Xv, yv = _data(48, seed=1)
    kw = dict(module="wdcnn", epochs=4, patience=None, select="val_macro_f1", seed=3,
              class_weight="balanced", schedule="cosine", shift=True, device="cpu",
              representation="log_envelope", sample_rate_hz=FS)
    a = TorchClassifier(**kw).fit(X, y, Xv, yv)
    f1 = [h["val_macro_f1"] for h in a.history_]
    assert len(f1) == 4  # no early stop: the whole budget
    assert a.best_epoch_ == int(np.argmax(f1)) and a.val_macro_f1_ == max(f1)
    b = TorchClassifier(**kw).fit(X, y, Xv, yv)
    np.testing.assert_array_equal(a.predict_proba(Xv), b.predict_proba(Xv))  # seeded shifts
    # the representation's level is kept: one offset per channel, not each window's mean
    assert a.offset_.shape == (1, 1, 1)


def test_a_saved_recipe_model_predicts_as_in_memory(tmp_path):
    from brsbench.models.persist import load_model, save_model

    X, y = _data()
    est = TorchClassifier(module="wdcnn", epochs=1, device="cpu", representation="log_envelope",
                          sample_rate_hz=FS).fit(X, y)
    save_model(est, str(tmp_path / "m"), {"model": "x", "task": "detect"})
    loaded, _ = load_model(str(tmp_path / "m"))
    np.testing.assert_allclose(loaded.predict_proba(X), est.predict_proba(X), rtol=1e-6)


def test_speed_input_is_one_more_channel_and_travels(tmp_path):
    from brsbench.models.persist import load_model, save_model

    X, y = _data()
    speed = np.where(y == 1, 100.0, 50.0) * (1 + 0.01 * np.arange(len(y)) / len(y))
    est = TorchClassifier(module="wdcnn", epochs=1, device="cpu", speed_input=True).fit(
        X, y, speed=speed)
    assert est.input_shape_ == (2, 2048)
    with pytest.raises(ValueError, match="speed_input=True needs"):  # due in prediction
        est.predict_proba(X)
    with pytest.raises(ValueError, match="speed_input=True needs"):  # and in training
        TorchClassifier(module="wdcnn", epochs=1, device="cpu", speed_input=True).fit(X, y)
    p = est.predict_proba(X, speed=speed)
    save_model(est, str(tmp_path / "m"), {"model": "x", "task": "detect"})
    loaded, _ = load_model(str(tmp_path / "m"))
    np.testing.assert_allclose(loaded.predict_proba(X, speed=speed), p, rtol=1e-6)
    # the speed reaches the network: another speed, other probabilities
    assert not np.allclose(est.predict_proba(X, speed=speed * 3), p)
