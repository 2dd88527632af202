"""Does the kernel's defect excitation equal eq. 1, and do its breakpoints bound the windows?"""

import math

import numpy as np
import pytest

from brsbench.config import SimulateConfig
from brsbench.generator import _kernels as K
from brsbench.generator.geometry import characteristic_frequencies, defect_depth_m, get_bearing
from brsbench.generator.simulate import pack_params


def _params(defect_mm, speed_rpm=4000.0, phi0=1.0):
    cfg = SimulateConfig(speed_rpm=speed_rpm, defect_mm=defect_mm)
    draws = {"theta0_front": 0.1, "theta0_rear": 0.2, "phi0": phi0}
    return pack_params(cfg, get_bearing("7012C"), get_bearing("7009C"), draws)


def _eq1(t, phi0, wb, dw, tr):
    """docs/model.md section 5 (eq. 1), written out for the outer-race and the inner-race window."""
    phi = phi0 + wb * t
    for theta in (phi % (2 * math.pi), (phi - math.pi) % (2 * math.pi)):
        if 0 <= theta <= tr / 2:
            return dw / 2 * (1 - math.cos(theta))
        if tr / 2 < theta <= tr:
            return dw / 2 * (1 - math.cos(tr - theta))
    return 0.0


@pytest.mark.parametrize("mm", [0.15, 0.3, 0.6])
def test_kernel_equals_eq1(mm):
    p = _params(mm)
    wb = 2 * math.pi * characteristic_frequencies("7009C", 4000)["bsf"]
    tr = 2 * math.asin(mm / 8.7)
    ts = np.linspace(0, 0.01, 200_001)
    got = np.array([K.defect_displacement(t, p) for t in ts])
    want = np.array([_eq1(t, 1.0, wb, 8.7e-3, tr) for t in ts])
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-18)
    # the grid (50 ns) falls within 0.2 % of the peak; the exact peak is checked below
    assert got.max() == pytest.approx(defect_depth_m("7009C", mm), rel=2e-3)


def test_healthy_ball_has_no_excitation_and_no_breakpoints():
    p = _params(0.0)
    assert K.defect_displacement(0.123, p) == 0.0
    assert K.next_breakpoint(0.0, p) == np.inf


def test_breakpoints_are_window_start_middle_end():
    mm, speed = 0.15, 4000.0
    p = _params(mm, speed)
    bsf = characteristic_frequencies("7009C", speed)["bsf"]
    tr = 2 * math.asin(mm / 8.7)
    wb = 2 * math.pi * bsf
    t, edges = 0.0, []
    while len(edges) < 30:
        t = K.next_breakpoint(t, p)
        edges.append(t)
    edges = np.array(edges)
    assert np.all(np.diff(edges) > 0)
    # two windows per ball revolution (outer race, inner race), each 3 edges
    period = math.pi / wb
    starts = edges[np.isclose((1.0 + wb * edges) % math.pi, 0, atol=1e-9)
                   | np.isclose((1.0 + wb * edges) % math.pi, math.pi, atol=1e-9)]
    np.testing.assert_allclose(np.diff(starts), period, rtol=1e-9)
    # duration theta_R / w_b: about 24 us for 0.15 mm at 4000 rpm (docs/model.md section 5)
    assert tr / wb == pytest.approx(24e-6, rel=0.05)
    for t0 in starts[:4]:
        mid, end = t0 + 0.5 * tr / wb, t0 + tr / wb
        assert np.min(np.abs(edges - mid)) < 1e-12 and np.min(np.abs(edges - end)) < 1e-12
        assert K.defect_displacement(mid, p) == pytest.approx(defect_depth_m("7009C", mm), rel=1e-9)
        assert K.defect_displacement(t0 + 0.01 * tr / wb, p) > 0
        assert K.defect_displacement(end + 1e-9, p) == 0.0
