"""Does the answer converge? Halving the step (rk4) or the tolerances (dopri5) must move the
acceleration RMS and the envelope amplitude at fb by under 1 % (docs/model.md section 7).

``fb amplitude`` is the envelope-spectrum amplitude at fb, the diagnostic quantity: at the
speed extremes the raw spectrum's line at fb is 1e-5 of the signal RMS, well below any
sensor's dynamic range, while the envelope line is what a detector reads.

The default tier checks four speeds over 0.5 s; the slow tier the whole 1,000-50,000 rpm range
over 1 s. Speeds where the default model's motion is chaotic (about 12,000-15,000 rpm) are
checked on statistics only: a chaotic trajectory does not converge under refinement, its RMS
over a long record does.
"""

import numpy as np
import pytest

from brsbench.analysis.spectra import ENVELOPE_BAND_HZ, envelope_spectrum, peak_near
from brsbench.generator import simulate

DEFAULT = dict(rtol=1e-8, atol_disp_m=1e-12, atol_vel_m_s=1e-9)
HALF = {k: v / 2 for k, v in DEFAULT.items()}


def _measures(sim):
    a = sim["acc_y4"].astype(np.float64)
    freqs, env = envelope_spectrum(a, sim.sample_rate_hz, ENVELOPE_BAND_HZ)
    return np.array([a.std(), peak_near(freqs, env, sim.frequencies["fb"], 1)[1]])


def _run(speed, duration, **integrator):
    return _measures(simulate(speed_rpm=speed, defect_mm=0.15, duration_s=duration,
                              integrator=integrator))


def _check(speed, duration):
    dp = _run(speed, duration, method="dopri5", **DEFAULT)
    dp_half = _run(speed, duration, method="dopri5", **HALF)
    rk = _run(speed, duration, method="rk4", substeps=2)
    rk_half = _run(speed, duration, method="rk4", substeps=4)
    np.testing.assert_allclose(dp_half, dp, rtol=0.01, err_msg="dopri5, tolerances halved")
    np.testing.assert_allclose(rk_half, rk, rtol=0.01, err_msg="rk4, step halved")
    # and the two integrators agree with each other
    np.testing.assert_allclose(dp, rk_half, rtol=0.01, err_msg="dopri5 against rk4")


@pytest.mark.parametrize("speed", [1000.0, 4000.0, 25000.0, 50000.0])
def test_converges(speed):
    _check(speed, 0.5)


@pytest.mark.slow
@pytest.mark.parametrize("speed", [1000.0, 2000.0, 4000.0, 6000.0, 9000.0, 11000.0, 16000.0,
                                   20000.0, 24000.0, 30000.0, 37000.0, 40000.0, 41000.0,
                                   45000.0, 50000.0])
def test_converges_over_the_whole_range(speed):
    _check(speed, 1.0)


@pytest.mark.slow
def test_chaotic_speed_converges_in_statistics():
    dp = _run(13000.0, 1.0, method="dopri5", **DEFAULT)
    dp_half = _run(13000.0, 1.0, method="dopri5", **HALF)
    rk = _run(13000.0, 1.0, method="rk4", substeps=4)
    assert dp_half[0] == pytest.approx(dp[0], rel=0.02)
    assert rk[0] == pytest.approx(dp[0], rel=0.03)
