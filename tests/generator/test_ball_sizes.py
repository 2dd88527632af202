"""Balls of unequal sizes in the test bearing (docs/model.md section 17): the draw, the default
left bit for bit, the cage-frequency line the turning pattern of sizes makes, the envelope line
it adds to an outer-race defect, and convergence under refinement. The kernels against the
independent scipy implementation: tests/generator/test_oracle.py."""

import numpy as np
import pytest

from brsbench.analysis.spectra import (ENVELOPE_BAND_HZ, amplitude_spectrum, envelope_spectrum,
                                       line_prominence, peak_near)
from brsbench.config import SimulateConfig, load
from brsbench.generator import _kernels as K
from brsbench.generator import simulate
from brsbench.generator.simulate import ball_sizes, prepare
from refinement import assert_refinement_within_one_percent


def test_the_sizes_have_zero_mean_the_configured_rms_and_come_from_the_seed():
    e = ball_sizes(3, 9, 0.4)
    assert e.shape == (9,) and abs(e.mean()) < 1e-20
    assert np.sqrt(np.mean(e ** 2)) == pytest.approx(0.4e-6, rel=1e-12)
    assert np.array_equal(e, ball_sizes(3, 9, 0.4))
    assert not np.allclose(e, ball_sizes(4, 9, 0.4))
    assert np.allclose(ball_sizes(3, 9, 0.8), 2 * e)  # seed: the pattern; key: its scale


def test_the_sizes_sit_in_the_test_bearings_table_and_nowhere_else():
    cfg = {"speed_rpm": 4000.0, "defect_mm": 0.4, "seed": 3}
    off = prepare(load(SimulateConfig, cfg)).params
    on = prepare(load(SimulateConfig, {**cfg, "rotor": {"ball_size_um": 0.4}})).params
    z = int(on[K.P_BRG + K.BLOCK + K.B_Z])  # the rear bearing, the test bearing by default
    assert on[K.P_BALL_VAR] == 1.0 and off[K.P_BALL_VAR] == 0.0
    assert np.array_equal(on[K.P_BALL_E:K.P_BALL_E + z], ball_sizes(3, z, 0.4))
    assert not on[K.P_BALL_E + z:].any() and not off[K.P_BALL_E:].any()
    assert np.array_equal(np.delete(on, np.r_[K.P_BALL_VAR:K.N_PARAMS]),
                          np.delete(off, np.r_[K.P_BALL_VAR:K.N_PARAMS]))
    assert K.general_defect(on) and not K.general_defect(off)
    # a size-zero spread is the paper's model, bit for bit
    kw = dict(speed_rpm=4000.0, defect_mm=0.4, duration_s=0.05, settle_s=0.05)
    assert np.array_equal(simulate(**kw).signals,
                          simulate(**kw, rotor={"ball_size_um": 0.0}).signals)


def test_the_sizes_are_refused_outside_their_range():
    with pytest.raises(ValueError, match=r"rotor.ball_size_um.*-0.1"):
        simulate(speed_rpm=4000.0, defect_mm=0.0, duration_s=0.05,
                 rotor={"ball_size_um": -0.1})


def _line(x, fs, f0):
    f, amp = amplitude_spectrum(x - x.mean(), fs)
    return f, amp, peak_near(f, amp, f0, search_bins=1)


def test_a_healthy_bearing_with_unequal_balls_shows_the_cage_frequency():
    """Equal balls load the journal with the ball passing frequency Z f_c alone; a pattern of
    sizes turns with the cage, so the contact force, and the journal, move at f_c itself."""
    kw = dict(speed_rpm=4000.0, defect_mm=0.0, clearance_um=2.0, seed=2, duration_s=1.0,
              settle_s=0.2, channels=["disp_y4"])
    equal = simulate(**kw)
    unequal = simulate(**kw, rotor={"ball_size_um": 0.5})
    fc = equal.frequencies["fc"]
    f, amp, (fp, peak) = _line(unequal["disp_y4"].astype(float), unequal.sample_rate_hz, fc)
    assert abs(fp - fc) <= f[1] - f[0]
    assert line_prominence(f, amp, fc) > 10.0 ** (20 / 20)  # 20 dB over its neighbourhood
    _, amp0, (_, peak0) = _line(equal["disp_y4"].astype(float), equal.sample_rate_hz, fc)
    assert peak > 30.0 * peak0


def test_unequal_balls_give_an_outer_race_defect_a_cage_line_in_its_envelope():
    """Each ball meets the pit in turn with its own load: the impacts repeat their strengths
    once per cage turn, so the envelope shows f_c beside BPFO."""
    kw = dict(speed_rpm=4000.0, defect_mm=0.3, seed=7, duration_s=1.0, channels=["acc_y4"],
              defect_location="outer")

    def cage_line(**rotor):
        s = simulate(**kw, rotor=rotor)
        f, env = envelope_spectrum(s["acc_y4"], s.sample_rate_hz, ENVELOPE_BAND_HZ)
        fc = s.frequencies["fc"]
        assert abs(peak_near(f, env, s.frequencies["bpfo"], 1)[0] - s.frequencies["bpfo"]) \
            <= f[1] - f[0]
        return 20 * np.log10(line_prominence(f, env, fc))

    assert cage_line(ball_size_um=0.5) > cage_line() + 10.0


@pytest.mark.parametrize("location, model", [
    ("ball", dict(profile="paper")),
    ("outer", dict(profile="rough", roughness_um=0.5, jitter_pct=2.0)),
])
def test_refinement_moves_rms_and_the_cage_line_by_under_one_percent(location, model):
    def measure(**integrator):
        s = simulate(speed_rpm=4000.0, defect_mm=0.4, seed=3, duration_s=0.5, settle_s=0.1,
                     channels=["acc_y4", "disp_y4"], defect_location=location,
                     defect_model=model, rotor={"ball_size_um": 0.5}, integrator=integrator)
        d = s["disp_y4"].astype(float)
        return s["acc_y4"].astype(float).std(), _line(d, s.sample_rate_hz,
                                                      s.frequencies["fc"])[2][1]

    assert_refinement_within_one_percent(measure)
