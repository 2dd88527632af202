"""Do the 3D feature transformers keep their contract and equal closed forms; do the 2D
stages pass scikit-learn's estimator checks?"""

import numpy as np
import pytest
import sklearn
from sklearn.base import clone
from sklearn.utils.estimator_checks import parametrize_with_checks

from brsbench.models.classical import EnvelopeRule
from brsbench.models.features import BandEnergies, EnvelopeAmplitudes, TimeStats

FS = 25600.0


@parametrize_with_checks([EnvelopeRule()])
def test_sklearn_checks_on_the_2d_stages(estimator, check):
    check(estimator)


def _sine(n=4, ch=2, t=2048, f=400.0, amp=2.0):
    tt = np.arange(t) / FS
    return np.tile(amp * np.sin(2 * np.pi * f * tt), (n, ch, 1))


def test_time_stats_of_a_sine():
    x = _sine(f=32 * FS / 2048)  # 32 whole periods in the window
    out = TimeStats().fit(x).transform(x).reshape(4, 2, 8)
    rms, kurt, skew, crest, shape, impulse, clearance, p2p = out[0, 0]
    assert rms == pytest.approx(2 / np.sqrt(2), rel=1e-6)
    assert kurt == pytest.approx(1.5, rel=1e-6)
    assert abs(skew) < 1e-6
    assert crest == pytest.approx(np.sqrt(2), rel=1e-3)
    assert shape == pytest.approx(np.pi / (2 * np.sqrt(2)), rel=1e-3)
    assert impulse == pytest.approx(np.pi / 2, rel=1e-3)
    assert p2p == pytest.approx(4.0, rel=1e-3)


def test_band_energies_find_the_tone():
    x = _sine(f=FS / 2048 * 200)  # bin 200 of 1025: in band 3 of 16
    out = BandEnergies(n_bands=16).fit(x).transform(x).reshape(4, 2, 16)
    assert np.argmax(out[0, 0]) == 200 * 16 // 1025
    assert BandEnergies(4).fit(x).get_feature_names_out()[0] == "ch0_band0"


def test_envelope_amplitudes_find_the_modulation():
    t = np.arange(2048) / FS
    fb = 437.5  # 35 bins of 12.5 Hz
    carrier = np.sin(2 * np.pi * 4000 * t)
    x = np.stack([(1 + 0.5 * np.cos(2 * np.pi * fb * t)) * carrier] * 3)[:, None, :]
    freqs = np.array([[fb, 100.0]] * 3)
    env = EnvelopeAmplitudes(sample_rate_hz=FS, lines=("fb", "other"))
    out = env.fit(x, freqs=freqs).transform(x, freqs=freqs)
    assert out.shape == (3, 2)
    assert out[0, 0] > 2.0  # the modulation line stands > 100x above the floor
    assert out[0, 1] < out[0, 0] - 1.5
    with pytest.raises(ValueError, match="needs freqs"):
        env.transform(x)
    with pytest.raises(ValueError, match="shape"):
        env.transform(x, freqs=freqs[:, :1])


def test_a_local_floor_is_the_median_of_the_lines_neighbourhood_and_ignores_a_general_rise():
    """floor="local": the line over the median of the envelope spectrum's bins 3 to 10 away
    (2 % of the line wider than that, never here), read by hand from the same spectrum; and a
    window whose envelope spectrum rises as a whole (impulses at random times besides the
    line's modulation) keeps the line's local height, where over the whole spectrum's median
    it moves."""
    from brsbench.analysis.spectra import ENVELOPE_BAND_HZ, envelope_spectrum
    rng = np.random.default_rng(4)
    t = np.arange(4096) / FS
    fb = 437.5
    noise = rng.standard_normal((2, 4096))
    mod = (1 + 0.3 * np.cos(2 * np.pi * fb * t)) * noise[0]
    burst = mod.copy()
    for k in rng.choice(4096 - 64, 12, replace=False):  # aperiodic impulses
        burst[k:k + 64] += 8.0 * np.sin(2 * np.pi * 4000 * t[:64]) * np.exp(-t[:64] * 2000)
    x = np.stack([mod, burst])[:, None, :]
    freqs = np.array([[fb, 1.37 * fb]] * 2)
    local = EnvelopeAmplitudes(sample_rate_hz=FS, lines=("fb", "placebo"), floor="local")
    out = local.fit(x, freqs=freqs).transform(x, freqs=freqs)
    fe, spec = envelope_spectrum(x, FS, ENVELOPE_BAND_HZ)
    df = fe[1] - fe[0]
    for r in range(2):
        for j, f0 in enumerate(freqs[r]):
            k = int(round(f0 / df))
            near = np.r_[spec[r, 0, k - 10:k - 2], spec[r, 0, k + 3:k + 11]]
            want = np.log10(spec[r, 0, k - 1:k + 2].max() / np.median(near))
            assert out[r, j] == pytest.approx(want, rel=1e-9)
    assert out[0, 0] > out[0, 1] + 0.5  # the line stands out of its own neighbourhood
    glob = EnvelopeAmplitudes(sample_rate_hz=FS, lines=("fb", "placebo"))
    g = glob.fit(x, freqs=freqs).transform(x, freqs=freqs)
    # the impulses move the placebo's reading over the whole spectrum more than locally
    assert abs(out[1, 1] - out[0, 1]) < abs(g[1, 1] - g[0, 1])
    with pytest.raises(ValueError, match="EnvelopeAmplitudes.floor.*'peak'"):
        EnvelopeAmplitudes(floor="peak").fit(x, freqs=freqs)
    with pytest.raises(ValueError, match=r"EnvelopeAmplitudes.context_bins.*\[4, 1000\]"):
        EnvelopeAmplitudes(floor="local", context_bins=2).fit(x, freqs=freqs)
    # a loaded model's parameters are someone else's: checked at transform too, before any
    # allocation they size
    for key, bad in (("context_bins", 2_000_000), ("context_bins", "abc"), ("floor", "LOCAL")):
        fitted = clone(local).fit(x, freqs=freqs)
        setattr(fitted, key, bad)
        with pytest.raises(ValueError, match=f"EnvelopeAmplitudes.{key}"):
            fitted.transform(x, freqs=freqs)
    nan = freqs.copy()
    nan[1, 0] = np.nan
    with pytest.raises(ValueError, match=r"freqs\[1, 0\] \(the fb line\).*finite"):
        local.transform(x, freqs=nan)


@pytest.mark.parametrize("est", [TimeStats(), BandEnergies(8), EnvelopeAmplitudes(),
                                 EnvelopeAmplitudes(floor="local")])
def test_3d_contract(est):
    rng = np.random.default_rng(0)
    x = rng.standard_normal((5, 2, 2048)).astype(np.float32)
    kw = {"freqs": np.full((5, 4), 100.0)} if isinstance(est, EnvelopeAmplitudes) else {}
    a = clone(est).fit(x, **kw).transform(x, **kw)
    b = clone(est).fit(x, **kw).transform(x, **kw)
    assert a.shape[0] == 5 and a.ndim == 2 and np.all(np.isfinite(a))
    np.testing.assert_array_equal(a, b)  # deterministic
    np.testing.assert_allclose(clone(est).fit(x, **kw).transform(x[:2], **{
        k: v[:2] for k, v in kw.items()}), a[:2], rtol=1e-10)  # row-wise
    fitted = clone(est).fit(x, **kw)
    fitted._BLOCK = 2  # rows go through in blocks: the same features as in one go
    np.testing.assert_array_equal(fitted.transform(x, **kw), a)
    fitted._BLOCK = type(fitted)._BLOCK
    assert len(fitted.get_feature_names_out()) == a.shape[1]
    with pytest.raises(ValueError, match="n_cases, n_channels, n_timepoints"):
        clone(est).fit(x[:, 0, :])
    with pytest.raises(ValueError, match="fitted on"):
        fitted.transform(x[:, :1, :], **kw)
    bad = x.copy()
    bad[0, 0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        fitted.transform(bad, **kw)


def test_metadata_routing_through_a_pipeline():
    from brsbench.models.classical import make_logreg

    rng = np.random.default_rng(1)
    x = rng.standard_normal((20, 2, 2048))
    y = np.r_[np.zeros(10), np.ones(10)]
    freqs = np.full((20, 4), 100.0)
    with sklearn.config_context(enable_metadata_routing=True):
        model = make_logreg().fit(x, y, freqs=freqs)
        assert model.predict_proba(x, freqs=freqs).shape == (20, 2)


def test_log_rms_and_kurtosis_of_a_sine():
    import numpy as np
    import pytest

    from brsbench.models.features import TimeStats

    t = np.arange(4096) / 4096.0
    x = np.stack([3.0 * np.sin(2 * np.pi * 64 * t), np.sin(2 * np.pi * 32 * t)])[None]
    ts = TimeStats(names=("rms", "kurtosis"), log=True).fit(x)
    out = ts.transform(x)[0]
    np.testing.assert_allclose(out, [np.log(3 / np.sqrt(2)), np.log(1.5),
                                     np.log(1 / np.sqrt(2)), np.log(1.5)], rtol=1e-6)
    assert list(ts.get_feature_names_out()) == ["ch0_log_rms", "ch0_log_kurtosis",
                                                "ch1_log_rms", "ch1_log_kurtosis"]
    with pytest.raises(ValueError, match="skewness is signed"):
        TimeStats(names=("skewness",), log=True).fit(x).transform(x)
    with pytest.raises(ValueError, match="not time statistics"):
        TimeStats(names=("loudness",)).fit(x).transform(x)
