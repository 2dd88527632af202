"""Does the motion classifier give the known answers on systems whose motion is known?

The logistic map x -> r x (1 - x) has closed forms: a fixed point with multiplier 2 - r below
r = 3 (Lyapunov exponent ln|2 - r|), a 2-cycle up to 1 + sqrt(6) (exponent ln|4 + 2r - r^2| / 2),
the period-doubling cascade (period 4 at 3.5, 8 at 3.55), the period-3 window at 3.83 and
chaos at r = 4 with exponent ln 2. A damped linear oscillator under harmonic forcing is
period-1 with both exponents -c/2; Ueda's Duffing oscillator x'' + 0.05 x' + x^3 = 7.5 cos t is
chaotic; a rotation by irrational angles is quasi-periodic.
"""

import math

import numpy as np
import pytest

from brsbench.analysis.motion import (classify_motion, find_period, largest_lyapunov,
                                       zero_one_test)


def logistic(r, n=1000, burn=2000, x=0.3):
    out = np.empty(n)
    for i in range(burn + n):
        x = r * x * (1.0 - x)
        if i >= burn:
            out[i - burn] = x
    return out


def logistic_advance(r):
    return lambda y, yn, i: (r * y * (1 - y), r * yn * (1 - yn))


@pytest.mark.parametrize("r, period", [(2.8, 1), (3.2, 2), (3.5, 4), (3.55, 8), (3.83, 3)])
def test_logistic_periods(r, period):
    x = logistic(r)
    assert find_period(x, atol=1e-9) == period
    m = classify_motion(x, atol=1e-9)
    assert m.period == period and m.kind == ("period-1" if period == 1 else "period-n")
    assert m.label == f"period-{period}"


@pytest.mark.parametrize("r", [3.9, 4.0])
def test_logistic_chaos_by_the_zero_one_test(r):
    x = logistic(r)
    assert find_period(x, atol=1e-9) is None
    assert zero_one_test(x) > 0.95
    assert classify_motion(x).kind == "chaotic"


@pytest.mark.parametrize("r, exact", [
    (2.8, math.log(0.8)),
    (3.2, 0.5 * math.log(abs(4 + 2 * 3.2 - 3.2 ** 2))),
    (4.0, math.log(2.0)),
])
def test_logistic_lyapunov_exponent_closed_forms(r, exact):
    y0 = logistic(r, n=1)[None, :]
    lam = largest_lyapunov(logistic_advance(r), y0, 1e-9, 20000)
    assert lam.shape == (1,)
    # the fixed point and 2-cycle are exact; chaos converges as 1/sqrt(n)
    assert lam[0] == pytest.approx(exact, abs=2e-3 if r == 4.0 else 1e-6)


def test_lyapunov_decides_between_quasi_periodic_and_chaotic():
    x = logistic(4.0)
    assert classify_motion(x, lyapunov=0.69).kind == "chaotic"
    assert classify_motion(x, lyapunov=-0.1).kind == "quasi-periodic"  # the exponent rules


def rk4_flow(f, y, t, h, n):
    """A fixed-step RK4 over rows of states (independent of scipy and of the rotor code)."""
    for _ in range(n):
        k1 = f(t, y)
        k2 = f(t + h / 2, y + h / 2 * k1)
        k3 = f(t + h / 2, y + h / 2 * k2)
        k4 = f(t + h, y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += h
    return y


def ueda(t, y):
    return np.stack([y[..., 1], -0.05 * y[..., 1] - y[..., 0] ** 3 + 7.5 * np.cos(t)], axis=-1)


def damped(c):
    return lambda t, y: np.stack([y[..., 1], -c * y[..., 1] - 4.0 * y[..., 0] + np.cos(t)],
                                 axis=-1)


def stroboscopic(f, y0, n, burn, steps=100):
    h = 2 * np.pi / steps
    y = rk4_flow(f, np.array(y0, dtype=float), 0.0, h, burn * steps)
    out = np.empty((n, len(y0)))
    for k in range(n):
        y = rk4_flow(f, y, 2 * np.pi * (burn + k), h, steps)
        out[k] = y
    return out.T, y


def flow_advance(f, steps=100):
    h = 2 * np.pi / steps

    def advance(y, yn, i):  # both start at a multiple of the forcing period
        both = rk4_flow(f, np.concatenate([y, yn]), 2 * np.pi * i, h, steps)
        return both[:len(y)], both[len(y):]
    return advance


def test_forced_linear_oscillator_is_period_1_with_exponent_minus_c_over_2():
    c = 0.2
    sec, y_end = stroboscopic(damped(c), [1.0, 0.0], n=100, burn=200)
    amp = 1.0 / math.hypot(4.0 - 1.0, c)  # the steady amplitude
    m = classify_motion(sec, scale=2 * amp)
    assert m.kind == "period-1"
    # the section point is the steady response at t = 2 pi k: (x, v) = amp (cos p, sin p)
    phase = math.atan2(c, 3.0)
    np.testing.assert_allclose(sec[:, -1], [amp * math.cos(phase), amp * math.sin(phase)],
                               atol=1e-6)  # RK4 at 100 steps per period
    # weighing v by 1/omega makes the free motion circular: the norm decays as exp(-c t / 2)
    lam = largest_lyapunov(flow_advance(damped(c)), y_end[None, :], 1e-8, 30,
                           tau=2 * np.pi, weights=[1.0, 1.0 / math.sqrt(4.0 - c * c / 4)])
    assert lam[0] == pytest.approx(-c / 2, rel=1e-3)


def test_ueda_duffing_is_chaotic():
    sec, y_end = stroboscopic(ueda, [2.5, 0.0], n=400, burn=50)
    assert find_period(sec) is None
    assert zero_one_test(sec[0]) > 0.8
    lam = largest_lyapunov(flow_advance(ueda), y_end[None, :], 1e-8, 100, tau=2 * np.pi)
    assert lam[0] > 0.05  # per unit time; published values are about 0.1
    m = classify_motion(sec, lyapunov=float(lam[0]) * 2 * np.pi)
    assert m.kind == "chaotic"


def test_irrational_rotation_is_quasi_periodic():
    k = np.arange(1000)
    golden = (math.sqrt(5) - 1) / 2
    x = np.stack([np.cos(2 * np.pi * golden * k) + 0.3 * np.sin(2 * np.pi * math.sqrt(2) * k),
                  np.sin(2 * np.pi * golden * k)])
    assert find_period(x) is None
    m = classify_motion(x)
    assert m.kind == "quasi-periodic" and abs(m.k) < 0.1


def test_the_tolerance_is_what_it_says():
    x = np.tile([0.0, 1.0], 20) + np.r_[np.zeros(39), 2e-3]  # one point off by 2e-3 of the p-p
    assert find_period(x, rtol=1e-3) is None
    assert find_period(x, rtol=3e-3) == 2
    assert find_period(np.full(20, 5.0)) == 1  # a constant section needs no tolerance


def test_bad_input_names_the_argument():
    with pytest.raises(ValueError, match="max_period=8"):
        find_period(np.zeros(10))
    with pytest.raises(ValueError, match="NaN"):
        find_period(np.r_[np.zeros(30), np.nan])
    with pytest.raises(ValueError, match="chaos_k"):
        classify_motion(logistic(4.0), chaos_k=1.5)
    with pytest.raises(ValueError, match="d0"):
        largest_lyapunov(logistic_advance(4.0), [[0.3]], 0.0, 10)
    with pytest.raises(ValueError, match="at least 20"):
        zero_one_test(np.arange(5.0))
