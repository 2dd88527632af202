"""The measurement chain (docs/model.md section 13) and the validation of every new key."""

import numpy as np
import pytest

from brsbench.config import MeasurementConfig
from brsbench.generator import simulate
from brsbench.analysis.spectra import envelope_spectrum, line_prominence
from brsbench.generator.measurement import (apply_chain, background, housing_accelerance,
                                            rolloff_gain, sensor_response, shaft_modulation,
                                            sideband_list, structure_path, tone_list)

FS = 12_000.0
N = 24_000


def test_the_chain_at_its_defaults_changes_nothing():
    kw = dict(duration_s=0.1, settle_s=0.05)
    assert np.array_equal(simulate(**kw).signals,
                          simulate(**kw, measurement=MeasurementConfig()).signals)


def test_background_level_band_and_colour():
    m = MeasurementConfig(background_rms=0.5, background_alpha=1.5, background_low_hz=200.0,
                          background_high_hz=4000.0)
    x = background(N, FS, m, np.random.default_rng(0))
    assert np.sqrt(np.mean(x ** 2)) == pytest.approx(0.5, rel=1e-12)
    f = np.fft.rfftfreq(N, 1 / FS)
    p = np.abs(np.fft.rfft(x)) ** 2
    assert p[(f < 190.0) | (f > 4010.0)].max() < 1e-20 * p.max()  # nothing outside the band
    band = (f > 300.0) & (f < 3500.0)
    # the slope of log PSD against log f, over octave-averaged bins, is -alpha
    edges = np.geomspace(300.0, 3500.0, 8)
    fc = np.sqrt(edges[:-1] * edges[1:])
    pc = [p[(f >= a) & (f < b)].mean() for a, b in zip(edges[:-1], edges[1:])]
    slope = np.polyfit(np.log(fc), np.log(pc), 1)[0]
    assert slope == pytest.approx(-1.5, abs=0.15)
    assert band.any()


def test_tones_are_where_and_as_strong_as_configured():
    m = MeasurementConfig(shaft_harmonics=3, shaft_tone_rms=0.3, line_hz=60.0,
                          line_harmonics=2, line_tone_rms=0.2, tones_hz=[4144.0],
                          tones_rms=[0.1])
    fs_shaft = 30.0  # every tone on an exact bin of a 2 s record at 12 kHz
    np.testing.assert_allclose(tone_list(fs_shaft, m), [(30.0, 0.3), (60.0, 0.15), (90.0, 0.1),
                                                        (60.0, 0.2), (120.0, 0.1),
                                                        (4144.0, 0.1)], rtol=1e-12)
    x = apply_chain(np.zeros((1, N), np.float32), [True], FS, fs_shaft, m, seed=3)[0]
    amp = np.abs(np.fft.rfft(x.astype(float))) * 2 / N / np.sqrt(2)  # RMS per line
    f = np.fft.rfftfreq(N, 1 / FS)
    at = {fr: amp[np.argmin(abs(f - fr))] for fr in (30.0, 90.0, 120.0, 4144.0)}
    assert at[30.0] == pytest.approx(0.3, rel=1e-3)
    assert at[90.0] == pytest.approx(0.1, rel=1e-3)
    assert at[120.0] == pytest.approx(0.1, rel=1e-3)
    assert at[4144.0] == pytest.approx(0.1, rel=1e-3)


def test_modulated_tones_carry_their_sidebands_at_twice_the_line_frequency():
    # docs/model.md section 13: tone i times (1 + 2 sum_k r^k cos(2 pi 2 k line_hz t + psi)):
    # sideband pairs at +- 2 k line_hz with RMS r^k of the tone, an envelope line at 2 line_hz
    base = dict(line_hz=60.0, tones_hz=[4144.0, 0.5, 2500.0], tones_rms=[0.4, 0.0, 0.2],
                background_rms=0.3)
    m = MeasurementConfig(**base, tones_sidebands=2, tones_sideband_ratio=0.5)
    got = sideband_list(m)
    np.testing.assert_allclose(
        [(f, a) for f, a, _, _ in got],
        [(4024.0, 0.2), (4264.0, 0.2), (3904.0, 0.1), (4384.0, 0.1),
         (2380.0, 0.1), (2620.0, 0.1), (2260.0, 0.05), (2740.0, 0.05)], rtol=1e-12)
    assert sideband_list(MeasurementConfig(**base)) == []  # off by default
    # a lower sideband at or below 0 Hz is left out, not folded
    low = sideband_list(MeasurementConfig(line_hz=60.0, tones_hz=[150.0], tones_rms=[1.0],
                                          tones_sidebands=2))
    assert [f for f, *_ in low] == pytest.approx([30.0, 270.0, 390.0])
    zero = np.zeros((1, N), np.float32)
    x = apply_chain(zero, [True], FS, 30.0, m, seed=3)[0].astype(float)
    plain = apply_chain(zero, [True], FS, 30.0, MeasurementConfig(**base), seed=3)[0]
    f = np.fft.rfftfreq(N, 1 / FS)
    amp = np.abs(np.fft.rfft(x)) * 2 / N / np.sqrt(2)
    for fk, a, _, _ in got:
        assert amp[np.argmin(abs(f - fk))] == pytest.approx(a, abs=6e-3)  # the background's bin
    assert amp[np.argmin(abs(f - 4144.0))] == pytest.approx(0.4, abs=6e-3)
    # the background and the tones are the ones without sidebands: only the sidebands added
    side = x - plain
    sa = np.abs(np.fft.rfft(side)) * 2 / N / np.sqrt(2)
    assert sa[np.argmin(abs(f - 4144.0))] < 1e-4
    assert np.sqrt(np.mean(side ** 2)) == pytest.approx(
        np.sqrt(sum(a * a for _, a, _, _ in got)), rel=2e-2)
    # amplitude modulation, not phase: the envelope holds a line at 2 line_hz, far over its
    # floor, that the pure tone does not
    fe, env = envelope_spectrum(x, FS, (2000.0, 6000.0))
    fp, envp = envelope_spectrum(plain.astype(float), FS, (2000.0, 6000.0))
    assert line_prominence(fe, env, 120.0) > 30 * line_prominence(fp, envp, 120.0)


def test_sidebands_keep_their_tones_phase_on_every_channel_beside_shaft_and_line_tones():
    """Each pair's phases are its own tone's -+ psi (an amplitude modulation), with shaft and
    line tones before the fixed ones in the list and a silent tone among them; and every
    acceleration channel, not only the first, is its unmodulated record plus sidebands."""
    base = dict(shaft_harmonics=3, shaft_tone_rms=0.2, line_hz=60.0, line_harmonics=2,
                line_tone_rms=0.1, tones_hz=[4150.0, 3000.0, 2500.0],
                tones_rms=[0.4, 0.0, 0.3], background_rms=0.05)
    m = MeasurementConfig(**base, tones_sidebands=2, tones_sideband_ratio=0.4)
    n = int(FS)  # 1 s: every line on an integer-Hz bin
    zero = np.zeros((3, n), np.float32)
    accel = [True, False, True]
    x = apply_chain(zero, accel, FS, 30.0, m, seed=11).astype(float)
    plain = apply_chain(zero, accel, FS, 30.0, MeasurementConfig(**base), seed=11)
    side = x - plain
    assert not side[1].any()
    for c in (0, 2):
        spec = np.fft.rfft(x[c])
        for f0 in (4150, 2500):  # bin = Hz
            for k in (1, 2):
                lo, hi = spec[f0 - 120 * k], spec[f0 + 120 * k]
                # (phi - psi) + (phi + psi) = 2 phi, modulo 2 pi
                d = np.angle(lo * hi / spec[f0] ** 2)
                assert abs(d) < 0.05, (c, f0, k, d)  # the background moves it a little
                assert np.abs(lo) / np.abs(spec[f0]) == pytest.approx(0.4 ** k, rel=3e-2)
        # only the sidebands differ: nothing at the tones, the shaft and line lines, or the
        # background's bins between them
        sspec = np.abs(np.fft.rfft(side[c])) * 2 / n / np.sqrt(2)
        lines = sorted(int(round(f)) for f, *_ in sideband_list(m))
        rest = np.delete(sspec, lines)
        assert rest.max() < 1e-6 * sspec[lines].max()
    # the two channels draw their own sideband phases
    s0, s2 = np.fft.rfft(side[0]), np.fft.rfft(side[2])
    assert abs(np.angle(s0[4030] / s2[4030])) > 1e-3


def test_gain_scales_acceleration_channels_only_and_draws_follow_the_seed():
    rng = np.random.default_rng(1)
    sig = rng.standard_normal((2, 4096)).astype(np.float32)
    m = MeasurementConfig(gain_db=6.0)
    out = apply_chain(sig, [True, False], FS, 30.0, m, seed=0)
    np.testing.assert_allclose(out[0], sig[0] * 10 ** 0.3, rtol=1e-6)
    assert np.array_equal(out[1], sig[1])
    m = MeasurementConfig(background_rms=0.1, shaft_harmonics=2, shaft_tone_rms=0.1)
    a = apply_chain(sig, [True, True], FS, 30.0, m, seed=5)
    b = apply_chain(sig, [True, True], FS, 30.0, m, seed=5)
    c = apply_chain(sig, [True, True], FS, 30.0, m, seed=6)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert not np.allclose(a[0] - sig[0], a[1] - sig[1])  # channels draw their own


def test_simulate_applies_the_chain_to_acceleration_channels():
    kw = dict(duration_s=0.2, settle_s=0.05, channels=["acc_y4", "disp_y4"])
    clean = simulate(**kw)
    m = dict(background_rms=1.0, gain_db=-6.0)
    dirty = simulate(**kw, measurement=m)
    assert np.array_equal(clean["disp_y4"], dirty["disp_y4"])
    extra = dirty["acc_y4"] / 10 ** (-0.3) - clean["acc_y4"]
    assert np.sqrt(np.mean(extra.astype(float) ** 2)) == pytest.approx(1.0, rel=1e-3)


def test_a_housing_mode_accelerance_is_its_closed_form():
    # -w^2 / (w_h^2 - w^2 + 2 i zeta w_h w): (f / f_h)^2 far below, 1 / (2 zeta) at, 1 above
    h = housing_accelerance(np.array([10.0, 3000.0, 3e6]), 3000.0, 0.02)
    assert abs(h[0]) == pytest.approx((10.0 / 3000.0) ** 2, rel=1e-4)
    assert abs(h[1]) == pytest.approx(1 / 0.04, rel=1e-12)
    assert abs(h[2]) == pytest.approx(1.0, rel=1e-5)
    # the same as the ratio of polynomials s^2 / (s^2 + 2 zeta w_h s + w_h^2), s = i w
    from scipy.signal import freqs
    f = np.geomspace(5.0, 12000.0, 400)
    wh = 2 * np.pi * 3000.0
    _, ref = freqs([1.0, 0.0, 0.0], [1.0, 2 * 0.02 * wh, wh * wh], worN=2 * np.pi * f)
    np.testing.assert_allclose(housing_accelerance(f, 3000.0, 0.02), ref, rtol=1e-10)


@pytest.mark.parametrize("share", [1.0, 0.3])
def test_a_structural_background_is_the_same_draw_shaped_by_the_path_then_scaled(share):
    """docs/model.md section 13: background_structure_share s gives the background the power
    spectrum (1 - s) P / |P| + s P |path|^2 / |P path^2| from the same draws; bin by bin the
    record is the path-free one times the square root of that over P, and one constant."""
    from brsbench.config import HousingConfig, SensorConfig
    m = MeasurementConfig(background_rms=0.5, background_alpha=1.0, background_low_hz=20.0,
                          background_structure_share=share)
    sensor = SensorConfig(channel="acc_yh4", direct=1.0, freq_hz=[2500.0, 4200.0],
                          zeta=[0.02, 0.05], gain=[0.7, 0.3])
    path = structure_path("acc_yh4", HousingConfig(freq_x_hz=5000.0, freq_y_hz=1800.0,
                                                   zeta_y=0.03), sensor)
    plain = background(N, FS, m, np.random.default_rng(4))  # no path: as before
    assert np.array_equal(plain, background(N, FS, MeasurementConfig(
        background_rms=0.5, background_alpha=1.0, background_low_hz=20.0),
        np.random.default_rng(4)))
    shaped = background(N, FS, m, np.random.default_rng(4), path)
    assert np.sqrt(np.mean(shaped ** 2)) == pytest.approx(0.5, rel=1e-12)
    f = np.fft.rfftfreq(N, 1 / FS)
    band = f >= 20.0
    ratio = np.fft.rfft(shaped)[band] / np.fft.rfft(plain)[band]
    # y: the housing's y mode, then the mount
    h2 = np.abs(housing_accelerance(f[band], 1800.0, 0.03) * sensor_response(f[band], sensor)) ** 2
    p = f[band] ** -1.0
    want = np.sqrt((1 - share) / p.sum() + share * h2 / (p * h2).sum())
    c = ratio / want
    np.testing.assert_allclose(c, c[0], rtol=1e-8)  # real: the path's magnitude
    # a channel that is not the sensor's gets the housing's mode alone
    other = structure_path("acc_xh4", HousingConfig(freq_x_hz=5000.0), sensor)
    np.testing.assert_allclose(other(f[band]), housing_accelerance(f[band], 5000.0, 0.05))


def test_simulate_sends_the_background_through_the_recorded_housing_and_its_mount():
    rotor = dict(flexible_housings=True, rear_housing=dict(freq_y_hz=2000.0, zeta_y=0.02),
                 front_housing=dict(freq_y_hz=4500.0))
    sensor = dict(channel="acc_yh4", direct=1.0, freq_hz=[3500.0], zeta=[0.03], gain=[0.5])
    kw = dict(duration_s=0.2, settle_s=0.05, channels=["acc_yh4", "acc_yh2"], rotor=rotor,
              sensor=sensor, seed=5)
    m = dict(background_rms=20.0, background_alpha=0.5, background_low_hz=20.0)
    clean = simulate(**kw)
    out = simulate(**kw, measurement=m)
    through = simulate(**kw, measurement=dict(m, background_structure_share=1.0))
    f = np.fft.rfftfreq(clean.signals.shape[1], 1 / 25600.0)
    band = (f > 100.0) & (f < 10000.0)
    from brsbench.config import HousingConfig, SensorConfig
    for ch, housing in (("acc_yh4", HousingConfig(freq_y_hz=2000.0, zeta_y=0.02)),
                        ("acc_yh2", HousingConfig(freq_y_hz=4500.0))):
        a = np.fft.rfft((out[ch] - clean[ch]).astype(float))[band]
        b = np.fft.rfft((through[ch] - clean[ch]).astype(float))[band]
        want = np.abs(structure_path(ch, housing, SensorConfig(**sensor))(f[band]))
        c = b / a / want
        strong = np.abs(a) > 0.1 * np.median(np.abs(a))  # float32 records
        np.testing.assert_allclose(np.abs(c[strong]), np.median(np.abs(c[strong])), rtol=2e-2)
        rms = np.sqrt(np.mean((through[ch] - clean[ch]).astype(float) ** 2))
        assert rms == pytest.approx(20.0, rel=1e-3)


def test_a_structural_share_at_its_default_or_without_a_background_moves_no_hash():
    from brsbench.datasets.write import dataset_hash, to_generate_config
    base = dict(name="h", sweep=dict(speed_rpm=[1800.0], defect_mm=[0.0]))
    plain = dataset_hash(to_generate_config(base))
    assert dataset_hash(to_generate_config(dict(base, measurement=dict(
        background_structure_share=0.0)))) == plain
    assert dataset_hash(to_generate_config(dict(base, measurement=dict(
        background_structure_share=0.5)))) == plain  # no background: no row changes
    on = dict(background_rms=0.5)
    assert dataset_hash(to_generate_config(dict(base, measurement=dict(
        on, background_structure_share=0.5)))) != dataset_hash(to_generate_config(dict(
            base, measurement=on)))


def test_a_structural_share_with_a_drawn_background_is_in_the_hash():
    # a background drawn per simulation is a background: the share moves its rows
    from brsbench.datasets.write import dataset_hash, to_generate_config
    base = dict(name="h", sweep=dict(speed_rpm=[1800.0], defect_mm=[0.0]),
                randomize=[dict(key="measurement.background_rms", low=0.2, high=1.0)])
    assert dataset_hash(to_generate_config(dict(base, measurement=dict(
        background_structure_share=0.7)))) != dataset_hash(to_generate_config(base))


def test_a_drawn_structural_share_with_a_rotor_node_recorded_is_refused_before_the_run(
        tmp_path):
    """The first point's check resolves the base config; a share drawn per simulation is
    met by the simulator's own check of every point, before the target is touched: an
    existing dataset there stays whole, even with overwrite=true."""
    from brsbench.datasets.read import open_dataset
    from brsbench.datasets.write import validate, write_dataset
    out = tmp_path / "d"
    cfg = dict(name="h", out_dir=str(out), duration_s=0.1, settle_s=0.05,
               sample_rate_hz=12000.0, window=256, channels=["acc_yh4", "acc_y4"],
               rotor=dict(flexible_housings=True), progress=False,
               sweep=dict(speed_rpm=[1800.0], defect_mm=[0.0], n_draws=2),
               measurement=dict(background_rms=0.5), shard=dict(count=1))
    write_dataset(cfg)  # a dataset already there, without the share
    before = sorted(p.name for p in out.rglob("*"))
    drawn = dict(cfg, overwrite=True, randomize=[dict(
        key="measurement.background_structure_share", low=0.5, high=1.0)])
    validate(drawn)  # the base config (share 0) is fine
    with pytest.raises(ValueError) as info:
        write_dataset(drawn)
    msg = str(info.value)
    assert "simulation[seed=" in msg and "].measurement.background_structure_share" in msg
    assert "channel acc_y4" in msg and "drop its randomize entry" in msg, msg
    assert sorted(p.name for p in out.rglob("*")) == before
    open_dataset(str(out))  # still whole: every shard verified against its manifest
    write_dataset(dict(drawn, out_dir=str(tmp_path / "e"), channels=["acc_yh4", "disp_y4"]))


def _power_line(x, fs, f0):
    """The squared signal's Fourier coefficient at ``f0`` over its mean, times 2: the depth
    of the power's modulation at ``f0``."""
    t = np.arange(x.size) / fs
    p = x.astype(float) ** 2
    return 2.0 * abs(np.mean(p * np.exp(-2j * np.pi * f0 * t))) / np.mean(p)


@pytest.mark.parametrize("depths, seed", [([0.3], 11), ([0.2, 0.3], 11), ([0.2, 0.3], 0),
                                         ([0.0, 0.5], 2)])
def test_a_shaft_modulated_background_swings_by_its_closed_form_and_keeps_its_rms(depths, seed):
    """docs/model.md section 13: the background times 1 + sum_h m_h cos(2 pi h fs t + phi_h),
    renormalised to background_rms. Its power, (1 + sum m_h cos)^2, carries at fs the complex
    amplitude 2 m_1 e^(i phi_1) + m_1 m_2 e^(i (phi_2 - phi_1)) and at 2 fs 2 m_2 e^(i phi_2) +
    (m_1^2 / 2) e^(2 i phi_1), over a mean 1 + sum m_h^2 / 2, the phases child 7's; a white
    noise's own power lines are of order 1 / sqrt(n)."""
    from brsbench.generator.measurement import seed_stream
    shaft, n = 30.0, 8 * N  # the shaft's lines on exact bins of the 16 s record
    m = MeasurementConfig(background_rms=0.7, background_alpha=0.0,
                          background_shaft_modulation=depths)  # white: a short correlation
    x = apply_chain(np.zeros((1, n)), [True], FS, shaft, m, seed=seed)[0]
    assert np.sqrt(np.mean(x * x)) == pytest.approx(0.7, rel=1e-12)
    phi = seed_stream(seed, 7).uniform(0.0, 2.0 * np.pi, len(depths))
    (m1, m2), (p1, p2) = (depths + [0.0])[:2], (list(phi) + [0.0])[:2]
    mean = 1.0 + (m1 * m1 + m2 * m2) / 2.0
    at_fs = abs(2 * m1 * np.exp(1j * p1) + m1 * m2 * np.exp(1j * (p2 - p1))) / mean
    at_2fs = abs(2 * m2 * np.exp(1j * p2) + m1 * m1 / 2 * np.exp(2j * p1)) / mean
    assert _power_line(x, FS, shaft) == pytest.approx(at_fs, abs=0.02)
    assert _power_line(x, FS, 2 * shaft) == pytest.approx(at_2fs, abs=0.02)
    assert _power_line(x, FS, 1.5 * shaft) < 0.02  # between the harmonics: the noise alone
    # the factor itself, its phases given
    t = np.arange(1000) / FS
    f = shaft_modulation(t, shaft, MeasurementConfig(background_shaft_modulation=[0.5, 0.5]),
                         np.array([0.0, np.pi]))
    np.testing.assert_allclose(f, 1 + 0.5 * np.cos(2 * np.pi * shaft * t)
                               + 0.5 * np.cos(4 * np.pi * shaft * t + np.pi), atol=1e-12)
    assert f.min() >= 0.0


def test_a_modulation_deeper_than_the_steady_level_holds_the_level_at_zero():
    """Depths summing over 1 (a widened range's draw, say): the level is floored at zero over
    the part of a turn where the sum goes negative, as a load that lifts off passes nothing;
    the record keeps its RMS and is zero exactly where the factor is."""
    t = np.arange(4000) / FS
    m = MeasurementConfig(background_rms=0.5, background_shaft_modulation=[0.8, 0.6])
    f = shaft_modulation(t, 30.0, m, np.array([0.0, np.pi]))
    raw = 1 + 0.8 * np.cos(2 * np.pi * 30.0 * t) - 0.6 * np.cos(4 * np.pi * 30.0 * t)
    np.testing.assert_allclose(f, np.maximum(raw, 0.0), atol=1e-12)
    assert (raw < 0).any() and f.min() == 0.0  # 1 - 0.8 - 0.6 at half a turn
    m = MeasurementConfig(background_rms=0.5, background_shaft_modulation=[1.0, 1.0])
    x = apply_chain(np.zeros((1, N)), [True], FS, 30.0, m, seed=3)[0]
    assert np.sqrt(np.mean(x * x)) == pytest.approx(0.5, rel=1e-12)
    from brsbench.generator.measurement import seed_stream
    phi = seed_stream(3, 7).uniform(0.0, 2.0 * np.pi, 2)
    zero = shaft_modulation(np.arange(N) / FS, 30.0, m, phi) == 0.0
    assert zero.any() and np.all(x[zero] == 0.0) and np.all(x[~zero][:100] != 0.0)


def test_the_shaft_modulation_moves_no_other_draw_and_is_one_shaft_for_every_channel():
    base = MeasurementConfig(background_rms=0.5, shaft_harmonics=2, shaft_tone_rms=0.1,
                             tones_hz=[3000.0], tones_rms=[0.2], tones_sidebands=1,
                             tones_sideband_ratio=0.3)
    zeros = np.zeros((2, N))
    plain = apply_chain(zeros, [True, True], FS, 29.0, base, seed=5)
    off = apply_chain(zeros, [True, True], FS, 29.0,
                      MeasurementConfig(**{**base.__dict__, "background_shaft_modulation":
                                           [0.0, 0.0]}), seed=5)
    np.testing.assert_allclose(off, plain, rtol=0, atol=1e-12)
    mod = apply_chain(zeros, [True, True], FS, 29.0, MeasurementConfig(**{
        **base.__dict__, "background_shaft_modulation": [0.4]}), seed=5)
    # the tones are as before; the background is the same draw times the factor, rescaled
    tones = plain - np.stack([background(N, FS, base, r) for r in _chain_rngs(5, 2, base)])
    bg = mod - tones
    t = np.arange(N) / FS
    w = 2 * np.pi * 29.0 * t
    coefs = []
    for c in range(2):
        # bg = k (1 + a cos w t + b sin w t) plain: a least-squares fit, exact to round-off
        plain_bg = plain[c] - tones[c]
        basis = np.stack([plain_bg, plain_bg * np.cos(w), plain_bg * np.sin(w)], 1)
        k, a, b = np.linalg.lstsq(basis, bg[c], rcond=None)[0]
        np.testing.assert_allclose(basis @ [k, a, b], bg[c], atol=1e-9)
        assert np.hypot(a, b) / k == pytest.approx(0.4, rel=1e-6)
        coefs.append((a / k, b / k))
    np.testing.assert_allclose(coefs[0], coefs[1], rtol=1e-6)  # one shaft, one phase


def _chain_rngs(seed, n_channels, m):
    """The chain's stream after each channel's tone phases: the draw order of apply_chain."""
    from brsbench.generator.measurement import seed_stream, tone_list
    rng = seed_stream(seed, 3)
    out = []
    for _ in range(n_channels):
        rng.uniform(0.0, 2.0 * np.pi, len(tone_list(29.0, m)))
        state = rng.bit_generator.state
        copy = np.random.default_rng()
        copy.bit_generator.state = state
        out.append(copy)
        background(N, FS, m, rng)  # advance as the channel's background does
    return out


def test_a_shaft_modulation_moves_the_hash_only_where_it_moves_rows():
    """Empty or zeros: no row moves, no hash moves; set, it does; drawn, it does whatever its
    base value; with background_dir (the history track, whose real windows carry the
    background: history.linear_chain drops the simulated one) it moves no row and no hash."""
    from brsbench.datasets.write import content_config, dataset_hash, to_generate_config
    base = dict(name="h", sweep=dict(speed_rpm=[1800.0], defect_mm=[0.0]),
                measurement=dict(background_rms=0.5))

    def with_mod(mod, **kw):
        return dataset_hash(to_generate_config(dict(base, measurement=dict(
            background_rms=0.5, background_shaft_modulation=mod), **kw)))
    plain = dataset_hash(to_generate_config(base))
    assert with_mod([]) == plain and with_mod([0.0, 0.0]) == plain
    assert with_mod([0.2]) != plain
    drawn = [dict(key="measurement.background_shaft_modulation[0]", low=0.0, high=0.5)]
    assert with_mod([0.0], randomize=drawn) != dataset_hash(to_generate_config(
        dict(base, measurement=dict(background_rms=0.5, background_shaft_modulation=[0.0]))))
    hist = dict(base, background_dir="data/real")
    content = content_config(to_generate_config(dict(hist, measurement=dict(
        background_rms=0.5, background_shaft_modulation=[0.1, 0.1]))))
    assert content == content_config(to_generate_config(hist))


@pytest.mark.parametrize("order", [1, 4, 8])

def test_the_rolloff_is_the_butterworth_magnitude_on_acceleration_channels_only(order):
    """Every frequency bin of the channel is scaled by 1 / sqrt(1 + (f / fc)^(2n)): -3 dB at
    the corner, -6n dB per octave above it, nothing below it to within its own shape."""
    rng = np.random.default_rng(3)
    sig = rng.standard_normal((2, 8192))
    m = MeasurementConfig(rolloff_hz=2000.0, rolloff_order=order)
    out = apply_chain(sig, [True, False], FS, 30.0, m, seed=0)
    f = np.fft.rfftfreq(sig.shape[1], 1 / FS)
    ratio = np.abs(np.fft.rfft(out[0])) / np.abs(np.fft.rfft(sig[0]))
    np.testing.assert_allclose(ratio, 1 / np.sqrt(1 + (f / 2000.0) ** (2 * order)), rtol=1e-9)
    assert rolloff_gain(np.array([2000.0]), m)[0] == pytest.approx(2 ** -0.5)
    # far above the corner (16 and 32 times it) the slope is -6.02 dB per octave and order
    assert 20 * np.log10(rolloff_gain(np.array([64000.0]), m)[0]
                         / rolloff_gain(np.array([32000.0]), m)[0]) == pytest.approx(
        -6.02 * order, abs=0.02 * order)
    assert np.array_equal(out[1], sig[1])


def test_simulate_rolls_off_what_lies_above_the_corner():
    kw = dict(duration_s=0.2, settle_s=0.05, channels=["acc_y4", "disp_y4"])
    clean = simulate(**kw)
    rolled = simulate(**kw, measurement=dict(rolloff_hz=3000.0, rolloff_order=6))
    assert np.array_equal(clean["disp_y4"], rolled["disp_y4"])
    f = np.fft.rfftfreq(clean["acc_y4"].size, 1 / 25600.0)
    a, b = (np.abs(np.fft.rfft(x["acc_y4"].astype(float))) ** 2 for x in (clean, rolled))
    above, below = f > 6000.0, f < 1500.0
    assert b[above].sum() < 1e-3 * a[above].sum()  # 2 octaves up: -72 dB at order 6
    assert b[below].sum() == pytest.approx(a[below].sum(), rel=1e-3)


SHORT = dict(duration_s=0.01, settle_s=0.01)
FLEX = dict(flexible_housings=True)


@pytest.mark.parametrize("kwargs, key, words", [
    (dict(rotor=dict(rear_housing=dict(freq_y_hz=-5.0))), "rotor.rear_housing.freq_y_hz",
     "Hz"),
    (dict(rotor=dict(front_housing=dict(zeta_x=2.0))), "rotor.front_housing.zeta_x", "[0, 1]"),
    (dict(rotor=dict(front_housing=dict(mass_kg=0.0))), "rotor.front_housing.mass_kg", "kg"),
    (dict(channels=["acc_yh4"]), "channels[0]", "flexible_housings=true"),
    (dict(channels=["acc_yh3"], rotor=FLEX), "channels[0]", "housing of the bearing"),
    (dict(sensor=dict(channel="acc_y4", freq_hz=[3000.0], zeta=[0.0], gain=[1.0])),
     "sensor.zeta[0]", "(0, 1]"),
    (dict(sensor=dict(channel="acc_y4", freq_hz=[3000.0], zeta=[0.1], gain=[])),
     "sensor.zeta", "same length"),
    (dict(sensor=dict(channel="acc_x2", freq_hz=[3000.0], zeta=[0.1], gain=[1.0])),
     "sensor.channel", "acceleration channels recorded"),
    (dict(sensor=dict(freq_hz=[3000.0], zeta=[0.1], gain=[1.0])), "sensor.channel",
     "set sensor.channel"),
    (dict(sensor=dict(channel="acc_y4", freq_hz=[1e3] * 5, zeta=[0.1] * 5, gain=[1.0] * 5)),
     "sensor.freq_hz", "at most 4"),
    (dict(defect_model=dict(profile="spall")), "defect_model.profile", "'paper', 'edge'"),
    (dict(defect_model=dict(exit_fraction=0.0)), "defect_model.exit_fraction", "(0, 1]"),
    (dict(defect_model=dict(contact_share=1.5)), "defect_model.contact_share", "[0, 1]"),
    (dict(defect_model=dict(wander_hz=0.0)), "defect_model.wander_hz", "Hz"),
    (dict(measurement=dict(gain_db=90.0)), "measurement.gain_db", "dB"),
    (dict(measurement=dict(background_rms=-1.0)), "measurement.background_rms", "m/s^2"),
    (dict(measurement=dict(tones_hz=[100.0], tones_rms=[])), "measurement.tones_rms",
     "same length"),
    (dict(measurement=dict(background_low_hz=500.0, background_high_hz=100.0)),
     "measurement.background_high_hz", "low < high"),
    (dict(measurement=dict(rolloff_hz=0.0)), "measurement.rolloff_hz", "Hz"),
    (dict(measurement=dict(tones_sidebands=2)), "measurement.tones_sidebands",
     "without measurement.tones_hz"),
    (dict(measurement=dict(background_structure_share=1.5)),
     "measurement.background_structure_share", "[0, 1]"),
    (dict(measurement=dict(background_rms=0.5, background_structure_share=0.5)),
     "measurement.background_structure_share", "channel acc_x4; the structural"),
    (dict(channels=["acc_yh4", "acc_y2"], rotor=FLEX,
          measurement=dict(background_rms=0.5, background_structure_share=1.0)),
     "measurement.background_structure_share", "channel acc_y2; the structural"),
    (dict(channels=["acc_yh4"], measurement=dict(background_rms=0.5,
                                                 background_structure_share=1.0)),
     "channels[0]", "flexible_housings=true"),
    (dict(measurement=dict(rolloff_hz=5000.0, rolloff_order=0)), "measurement.rolloff_order",
     "[1, 16]"),
    (dict(measurement=dict(background_rms=0.5, background_shaft_modulation=[1.5])),
     "measurement.background_shaft_modulation[0]", "[0, 1]"),
    (dict(measurement=dict(background_shaft_modulation=[0.2])),
     "measurement.background_shaft_modulation", "without a background"),
])
def test_new_keys_are_validated_with_the_key_the_range_and_the_fix(kwargs, key, words):
    with pytest.raises(ValueError) as info:
        simulate(**SHORT, **kwargs)
    msg = str(info.value)
    assert key in msg and words in msg and "; " in msg, msg
