"""Housings (docs/model.md section 10) and the sensor path (section 11).

A rigid housing is the limit of a stiff one; the linearised system with housings rings at the
eigenvalues of its mass and stiffness matrices; the sensor channel is the housing's
acceleration through the closed-form ``H(s)``; the convergence contract holds with housings.
"""

import numpy as np
import pytest
from scipy.signal import freqs, lsim

from brsbench.analysis.spectra import ENVELOPE_BAND_HZ, envelope_spectrum, peak_near
from brsbench.config import SensorConfig, SimulateConfig, load
from brsbench.generator import sensor_response, simulate
from brsbench.generator.linear import linearize
from brsbench.generator import _kernels as K
from brsbench.generator.simulate import (channel_dof, integrator_settings, parse_channels,
                                         prepare, sample_from)

HOUSED = dict(flexible_housings=True,
              front_housing=dict(mass_kg=3.0, freq_x_hz=2500.0, freq_y_hz=3500.0),
              rear_housing=dict(mass_kg=1.5, freq_x_hz=4000.0, freq_y_hz=2800.0))


def _stiff(freq_hz):
    h = dict(mass_kg=2.0, freq_x_hz=freq_hz, freq_y_hz=freq_hz)
    return dict(flexible_housings=True, front_housing=h, rear_housing=h)


def test_a_stiff_housing_converges_to_the_rigid_one():
    kw = dict(speed_rpm=4000.0, defect_mm=0.3, duration_s=0.05, settle_s=0.05,
              channels=["acc_y4", "disp_x4"])
    rigid = simulate(**kw).signals.astype(np.float64)
    errors = []
    for f in (10_000.0, 40_000.0, 160_000.0):
        flex = simulate(**kw, rotor=_stiff(f)).signals.astype(np.float64)
        errors.append(np.linalg.norm(flex - rigid, axis=1) / np.linalg.norm(rigid, axis=1))
    errors = np.array(errors)
    # the housing's compliance falls as 1/f^2: each 4x in frequency cuts the gap by far
    assert np.all(errors[1] < errors[0] / 4) and np.all(errors[2] < errors[1] / 4), errors
    assert np.all(errors[2] < 0.01), errors


def test_eigenvalues_with_housings_are_the_simulated_ringing_frequencies():
    rotor = {**HOUSED, "c12": 0.0, "c23": 0.0, "c34": 0.0, "c45": 0.0, "c_n": 0.0, "e_um": 0.0}
    for h in ("front_housing", "rear_housing"):
        rotor[h] = {**rotor[h], "zeta_x": 0.0, "zeta_y": 0.0}
    cfg = load(SimulateConfig, dict(speed_rpm=0.01, defect_mm=0.0, clearance_um=1.0,
                                    duration_s=1.0, sample_rate_hz=20480.0, oversample=1,
                                    rotor=rotor,
                                    integrator=dict(atol_disp_m=1e-16, atol_vel_m_s=1e-13)))
    lm = linearize(cfg)
    assert lm.K.shape == (14, 14)
    freqs_lin = lm.natural_frequencies()
    prep = prepare(cfg)
    _, shapes = lm.modes()
    y0 = prep.y0.copy()
    kick = (shapes / np.abs(shapes).max(axis=0)).sum(axis=1)
    y0[:14] += 1e-9 * kick / np.abs(kick).max()
    names = [f"disp_{a}{n}" for a in "xy" for n in range(1, 6)] + \
        ["disp_xh2", "disp_xh4", "disp_yh2", "disp_yh4"]
    _, codes = parse_channels(names)
    n = int(cfg.duration_s * cfg.sample_rate_hz)
    out, _, failures = sample_from(prep.params[None], y0[None], np.zeros(1), np.zeros(1),
                                   np.full(1, 1.0 / cfg.sample_rate_hz), codes,
                                   integrator_settings(cfg.integrator)[None], n)
    assert failures == {}
    x = out[0] * np.hanning(n)
    amp = np.abs(np.fft.rfft(x, axis=1)).sum(axis=0)
    f = np.fft.rfftfreq(n, 1.0 / cfg.sample_rate_hz)
    inner = (amp[1:-1] > amp[:-2]) & (amp[1:-1] > amp[2:]) & (f[1:-1] > 50.0)
    idx = np.where(inner)[0] + 1
    peaks = np.sort(f[idx[np.argsort(amp[idx])[-14:]]])
    np.testing.assert_allclose(peaks, freqs_lin, atol=1.5 * (f[1] - f[0]))
    # the housings add four modes; those near their own frequencies stay near them
    assert freqs_lin.max() > 3000.0


def _transfer_function(sensor):
    """H(s) of the sensor path as one ratio of polynomials, built with numpy alone."""
    num, den = np.poly1d([sensor.direct]), np.poly1d([1.0])
    for f, z, g in zip(sensor.freq_hz, sensor.zeta, sensor.gain):
        wk = 2 * np.pi * f
        d = np.poly1d([1.0, 2 * z * wk, wk * wk])
        num, den = num * d + np.poly1d([g * wk * wk]) * den, den * d
    return num.coeffs, den.coeffs


SENSOR = SensorConfig(channel="acc_yh4", direct=0.3, freq_hz=[1800.0, 3900.0],
                      zeta=[0.03, 0.08], gain=[1.0, 0.6])


def test_the_closed_form_response_is_the_transfer_function():
    f = np.linspace(0.0, 20_000.0, 401)
    _, want = freqs(*_transfer_function(SENSOR), 2 * np.pi * f)
    np.testing.assert_allclose(sensor_response(f, SENSOR), want, rtol=1e-12, atol=1e-12)
    assert sensor_response(np.array([0.0]), SENSOR)[0].real == pytest.approx(1.9)  # d + sum g
    # a light mode's peak is about gain / (2 zeta) over the rest
    assert abs(sensor_response(np.array([1800.0]), SENSOR)[0]) > 0.8 / (2 * 0.03)


def test_the_sensor_channel_is_the_housing_through_its_transfer_function():
    """Recorded in one run, the housing's acceleration and the sensor's reading are related
    by H(s) exactly: scipy's lsim of the raw channel through H gives the sensor channel."""
    cfg = load(SimulateConfig, dict(speed_rpm=4000.0, defect_mm=0.5, rotor=HOUSED,
                                    channels=["acc_yh4"], seed=2, sensor=SENSOR))
    prep = prepare(cfg)
    codes = np.array([channel_dof("acc_yh4"), (K.CH_SENSOR, channel_dof("acc_yh4")[1])])
    fs, n = 409_600.0, 40_960  # 0.1 s, finely sampled so that lsim's interpolation is exact
    out, _, failures = sample_from(prep.params[None], prep.y0[None], np.zeros(1),
                                   np.full(1, 0.2), np.full(1, 1.0 / fs), codes,
                                   integrator_settings(cfg.integrator)[None], n)
    assert failures == {}
    raw, seen = out[0]
    t = np.arange(n) / fs
    _, want, _ = lsim(_transfer_function(SENSOR), raw, t)
    late = t > 0.05  # lsim starts at rest; the kernel's mount modes have settled for 0.2 s
    assert np.max(np.abs(want[late] - seen[late])) < 1e-3 * np.max(np.abs(seen[late]))
    assert np.std(seen[late]) > 1.2 * np.std(raw[late])  # the mount's resonances amplify


def _measures(sim):
    a = sim["acc_yh4"].astype(np.float64)
    freqs, env = envelope_spectrum(a, sim.sample_rate_hz, ENVELOPE_BAND_HZ)
    return np.array([a.std(), peak_near(freqs, env, sim.frequencies["fb"], 1)[1]])


@pytest.mark.parametrize("speed", [1000.0, 25000.0])
def test_converges_with_housings(speed):
    """docs/model.md section 7's contract with housings and a sensor path: halving the
    tolerances or the rk4 step moves the housing channel's RMS and fb line by under 1 %."""
    sensor = dict(channel="acc_yh4", freq_hz=[3000.0], zeta=[0.05], gain=[1.0])

    def run(**integrator):
        return _measures(simulate(speed_rpm=speed, defect_mm=0.15, duration_s=0.5,
                                  rotor=HOUSED, sensor=sensor, channels=["acc_yh4"],
                                  integrator=integrator))

    default = dict(rtol=1e-8, atol_disp_m=1e-12, atol_vel_m_s=1e-9)
    dp = run(**default)
    dp_half = run(**{k: v / 2 for k, v in default.items()})
    rk = run(method="rk4", substeps=2)
    rk_half = run(method="rk4", substeps=4)
    np.testing.assert_allclose(dp_half, dp, rtol=0.01, err_msg="dopri5, tolerances halved")
    np.testing.assert_allclose(rk_half, rk, rtol=0.01, err_msg="rk4, step halved")
    np.testing.assert_allclose(dp, rk_half, rtol=0.01, err_msg="dopri5 against rk4")
