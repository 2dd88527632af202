"""Is the physics right? docs/model.md section 7 on the default model at 4000 and 6000 rpm.

One record per (speed, defect size), 1 s at 25,600 Hz (1 Hz bins), shared by the tests.
Spectral lines must sit within one bin of the formulas of section 3 and stand well above the
spectrum around them (``line_prominence``: the line over the median within +-2 %).
"""

import numpy as np
import pytest
from scipy.stats import kurtosis

from brsbench.analysis.spectra import (
    ENVELOPE_BAND_HZ,
    amplitude_spectrum,
    envelope_spectrum,
    line_prominence,
    peak_near,
)
from brsbench.generator import simulate

SPEEDS = (4000.0, 6000.0)
SIZES = (0.0, 0.15, 0.3, 0.6)
PROMINENT = 10.0  # a line stands out: 10x the median of its neighbourhood


@pytest.fixture(scope="module")
def records():
    cases = [dict(speed_rpm=s, defect_mm=d, seed=7) for s in SPEEDS for d in SIZES]
    sims = [simulate(**c, channels=["acc_x4", "acc_y4", "vel_y4"]) for c in cases]
    return {(c["speed_rpm"], c["defect_mm"]): s for c, s in zip(cases, sims)}


def _within_one_bin(freqs, amp, f0):
    df = freqs[1] - freqs[0]
    fp, _ = peak_near(freqs, amp, f0, search_bins=1)
    return abs(fp - f0) <= df


def _env(sim):
    return envelope_spectrum(sim["acc_y4"], sim.sample_rate_hz, ENVELOPE_BAND_HZ)


@pytest.mark.parametrize("speed", SPEEDS)
@pytest.mark.parametrize("size", SIZES[1:])
def test_velocity_spectrum_shows_fs_and_fb(records, speed, size):
    sim = records[(speed, size)]
    f = sim.frequencies
    freqs, amp = amplitude_spectrum(sim["vel_y4"], sim.sample_rate_hz)
    for key in ("fs", "fb"):
        assert _within_one_bin(freqs, amp, f[key]), key
        assert line_prominence(freqs, amp, f[key]) > PROMINENT, key


@pytest.mark.parametrize("speed", SPEEDS)
@pytest.mark.parametrize("size", SIZES[1:])
def test_envelope_spectrum_shows_cage_ball_and_sidebands(records, speed, size):
    sim = records[(speed, size)]
    f = sim.frequencies
    freqs, env = _env(sim)
    lines = {"fc": f["fc"], "2fc": 2 * f["fc"], "3fc": 3 * f["fc"], "fb": f["fb"],
             "fb-fc": f["fb"] - f["fc"], "fb+fc": f["fb"] + f["fc"]}
    for name, f0 in lines.items():
        assert _within_one_bin(freqs, env, f0), name
        assert line_prominence(freqs, env, f0) > PROMINENT, name


@pytest.mark.parametrize("speed", SPEEDS)
def test_amplitudes_grow_with_defect_size(records, speed):
    env_fb, rms, peak = [], [], []
    for size in SIZES[1:]:
        sim = records[(speed, size)]
        freqs, env = _env(sim)
        env_fb.append(peak_near(freqs, env, sim.frequencies["fb"], 1)[1])
        rms.append(sim["acc_y4"].std())
        peak.append(np.abs(sim["acc_y4"]).max())
    for name, v in (("envelope at fb", env_fb), ("rms", rms), ("peak", peak)):
        assert np.all(np.diff(v) > 0), (name, v)


@pytest.mark.parametrize("speed", SPEEDS)
def test_kurtosis_far_above_three_with_a_defect_near_three_without(records, speed):
    healthy = kurtosis(records[(speed, 0.0)]["acc_y4"], fisher=False)
    assert abs(healthy - 3.0) < 1.0
    for size in SIZES[1:]:
        assert kurtosis(records[(speed, size)]["acc_y4"], fisher=False) > 8.0, size


@pytest.mark.parametrize("speed", SPEEDS)
def test_healthy_bearing_shows_no_fb_line(records, speed):
    sim = records[(speed, 0.0)]
    f = sim.frequencies
    for freqs, amp in (_env(sim), amplitude_spectrum(sim["vel_y4"], sim.sample_rate_hz)):
        assert line_prominence(freqs, amp, f["fb"]) < 3.0
    # while the defective bearing's line at fb is far above it
    freqs, env = _env(records[(speed, 0.15)])
    assert line_prominence(freqs, env, f["fb"]) > 30


def test_shaft_line_is_the_unbalance(records):
    # the velocity line at fs is the unbalance response: it grows as e w^2 with speed
    v = {}
    for speed in SPEEDS:
        sim = records[(speed, 0.0)]
        freqs, amp = amplitude_spectrum(sim["vel_y4"], sim.sample_rate_hz)
        v[speed] = peak_near(freqs, amp, speed / 60, 1)[1]
    assert v[6000.0] > v[4000.0]


def test_slip_lowers_the_cage_and_ball_lines():
    slip = 3.0
    sim = simulate(speed_rpm=6000.0, defect_mm=0.3, seed=7, slip_pct=slip, channels=["acc_y4"])
    f = sim.frequencies  # kinematic, without slip
    freqs, env = _env(sim)
    df = freqs[1] - freqs[0]
    for key in ("fc", "fb"):
        slipped = f[key] * (1 - slip / 100)
        fp, _ = peak_near(freqs, env, slipped, search_bins=1)
        assert abs(fp - slipped) <= df, key
        assert line_prominence(freqs, env, slipped) > PROMINENT
    # fb moves 20 Hz: nothing is left at the kinematic frequency (fc moves 1.3 Hz, within the
    # window's main lobe, so only fb can show this)
    assert line_prominence(freqs, env, f["fb"]) < 3.0
