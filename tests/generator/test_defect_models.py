"""The defect models beside eq. 1 (docs/model.md section 12): the edge impact and the wander
of the ball's spin axis. Their limits: off, each gives eq. 1 exactly; the edge's return rate is
its closed form; the share of passes that meet a race is the configured one."""

import math

import numpy as np
import pytest

from brsbench.config import SimulateConfig, load
from brsbench.generator import _kernels as K
from brsbench.generator import simulate
from brsbench.generator.simulate import prepare
from refinement import assert_refinement_within_one_percent

KW = dict(speed_rpm=4000.0, defect_mm=0.4, duration_s=0.2, settle_s=0.05)


def _params(**kw):
    return prepare(load(SimulateConfig, {**KW, **kw})).params


def test_the_options_off_give_eq1_bit_for_bit():
    paper = simulate(**KW).signals
    same = simulate(**KW, defect_model=dict(profile="paper", contact_share=1.0,
                                            wander_hz=50.0, exit_fraction=0.1)).signals
    assert np.array_equal(paper, same)
    p = _params()
    assert p[K.P_DEF_WANDER] == 0.0 and p[K.P_DEF_PROFILE] == 0.0


def _window_times(p, n, where):
    """Times at fraction ``where`` of the first n defect windows after t = 0.1 s."""
    wb, tr, phi0 = p[K.P_DEF_WB], p[K.P_DEF_TR], p[K.P_DEF_PHI0]
    k0 = math.ceil((phi0 + wb * 0.1) / math.pi)
    k = k0 + np.arange(n)
    return k, (k * math.pi + where * tr - phi0) / wb


def test_the_edge_profile_is_eq1_going_in_and_a_straight_return_coming_out():
    p = _params(defect_model=dict(profile="edge", exit_fraction=0.25))
    q = _params()
    tr, wb, r = p[K.P_DEF_TR], p[K.P_DEF_WB], p[K.P_DEF_R]
    deepest = r * (1 - math.cos(tr / 2))
    _, t_in = _window_times(p, 5, 0.3)
    for t in t_in:  # the way in is eq. 1's
        assert K.defect_displacement(t, p) == K.defect_displacement(t, q)
    _, t_rest = _window_times(p, 5, 0.8)  # resting at the deepest point
    for t in t_rest:
        assert K.defect_displacement(t, p) == pytest.approx(deepest, rel=1e-12)
    # the return: from the deepest point to zero over the last quarter of the half-window, a
    # constant rate deepest w_b / x, x = 0.25 theta_R / 2
    x = 0.25 * tr / 2
    _, t_out = _window_times(p, 5, 0.95)
    h = 1e-9
    for t in t_out:
        rate = (K.defect_displacement(t + h, p) - K.defect_displacement(t - h, p)) / (2 * h)
        assert rate == pytest.approx(-deepest * wb / x, rel=1e-5)
    # eq. 1's return is smooth: its rate vanishes at the window's end, the edge's does not
    _, t_end = _window_times(p, 1, 0.999)
    eq1_rate = (K.defect_displacement(t_end[0] + h, q)
                - K.defect_displacement(t_end[0] - h, q)) / (2 * h)
    assert abs(eq1_rate) < 0.01 * deepest * wb / x


def test_the_edge_return_rate_grows_with_width_and_speed():
    def rate(**kw):
        p = _params(defect_model=dict(profile="edge"), **kw)
        tr = p[K.P_DEF_TR]
        return p[K.P_DEF_R] * (1 - math.cos(tr / 2)) * p[K.P_DEF_WB] / p[K.P_DEF_EXIT]

    assert rate(defect_mm=0.6) > 1.4 * rate(defect_mm=0.3)
    assert rate(speed_rpm=8000.0) == pytest.approx(2 * rate(speed_rpm=4000.0), rel=1e-9)


def test_edge_impacts_integrate_as_accurately_as_eq1():
    def rms(**integrator):
        s = simulate(**KW, defect_model=dict(profile="edge", exit_fraction=0.2),
                     integrator=integrator, channels=["acc_y4"])
        return (s.signals[0].astype(float).std(),)

    assert_refinement_within_one_percent(
        rms, base=dict(rtol=1e-8, atol_disp_m=1e-12, atol_vel_m_s=1e-9))


@pytest.mark.parametrize("share", [0.1, 0.5, 0.8])
def test_the_share_of_passes_that_meet_a_race_is_the_configured_one(share):
    p = _params(defect_model=dict(contact_share=share, wander_hz=20.0))
    k, t_mid = _window_times(p, 40_000, 0.5)  # 40,000 passes: about 90 s, 1,800 wander times
    met = np.array([K.pass_meets(float(kk), p) for kk in k])
    assert met.mean() == pytest.approx(share, abs=0.03)
    # and the excitation follows the gate: the middle of a pass is deep exactly when it meets
    deep = np.array([K.defect_displacement(t, p) > 0 for t in t_mid[:2000]])
    assert np.array_equal(deep, met[:2000])
    # the wander is slow: consecutive passes mostly agree (a random gate would not)
    assert np.mean(met[1:] == met[:-1]) > 0.9


def test_no_pass_meets_at_share_zero():
    p = _params(defect_model=dict(contact_share=0.0))
    k, t_mid = _window_times(p, 500, 0.5)
    assert not any(K.defect_displacement(t, p) for t in t_mid)


def test_wander_draws_come_from_the_seed():
    a = _params(defect_model=dict(contact_share=0.5), seed=1)
    b = _params(defect_model=dict(contact_share=0.5), seed=1)
    c = _params(defect_model=dict(contact_share=0.5), seed=2)
    assert np.array_equal(a, b) and not np.array_equal(a[K.P_DEF_WAND:], c[K.P_DEF_WAND:])
    # drawing them leaves the start angles where they were
    assert np.array_equal(a[:K.P_DEF_WANDER], _params(seed=1)[:K.P_DEF_WANDER])
