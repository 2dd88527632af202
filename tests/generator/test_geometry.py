"""Do the bearing formulas give the published numbers and the closed forms?"""

import math

import numpy as np
import pytest
from scipy.special import ellipe, ellipk

from brsbench.generator import (
    ball_stiffness,
    bearing_names,
    characteristic_frequencies,
    defect_depth_m,
    get_bearing,
    hertz_coefficient,
)
from brsbench.generator.geometry import contact_curvatures, defect_span


def test_shipped_bearings():
    assert {"7009C", "7012C", "6205"} <= set(bearing_names())
    b = get_bearing("7009C")
    assert b.pitch_mm == pytest.approx(60.05)
    assert b.n_balls == 17 and get_bearing("7012C").n_balls == 19 and get_bearing("6205").n_balls == 9


def test_frequencies_7009c_hand_computed():
    # docs/model.md section 3, from the formulas by hand
    f4 = characteristic_frequencies("7009C", 4000)
    assert f4["fs"] == pytest.approx(66.6667, abs=1e-3)
    assert f4["fc"] == pytest.approx(28.67, abs=0.005)
    assert f4["fb"] == pytest.approx(451.1, abs=0.05)
    assert f4["fb"] == pytest.approx(2 * f4["bsf"])
    assert f4["bpfo"] == pytest.approx(17 * f4["fc"])
    assert f4["bpfi"] == pytest.approx(17 * (f4["fs"] - f4["fc"]))
    f6 = characteristic_frequencies("7009C", 6000)
    assert f6["fc"] == pytest.approx(43.00, abs=0.005)
    assert f6["fb"] == pytest.approx(676.7, abs=0.05)


def test_frequencies_within_one_percent_of_the_paper():
    f4 = characteristic_frequencies("7009C", 4000)
    f6 = characteristic_frequencies("7009C", 6000)
    assert f4["fc"] == pytest.approx(28.65, rel=0.01)
    assert f4["fb"] == pytest.approx(449.77, rel=0.01)
    assert f6["fb"] == pytest.approx(673.63, rel=0.01)
    # the paper's printed 6000 rpm theory (42.36 Hz) contradicts its own 4000 rpm value
    # (28.65 * 1.5 = 42.98); we match its experiment instead
    assert f6["fc"] == pytest.approx(43.15, rel=0.01)
    assert f6["fc"] == pytest.approx(1.5 * 28.65, rel=0.001)


def test_frequencies_6205_match_cwru_multiples():
    f = characteristic_frequencies("6205", 60.0)  # fs = 1 Hz: the multiples themselves
    assert f["fc"] == pytest.approx(0.3983, abs=2e-4)
    assert f["bpfo"] == pytest.approx(3.5848, abs=2e-4)
    assert f["bpfi"] == pytest.approx(5.4152, abs=2e-4)
    assert f["fb"] == pytest.approx(4.7135, abs=5e-4)


@pytest.mark.parametrize("name, expected", [("7009C", 9.1e9), ("7012C", 9.6e9), ("6205", 8.7e9)])
def test_ball_stiffness_matches_model_md(name, expected):
    assert ball_stiffness(name) == pytest.approx(expected, rel=0.01)


def test_6205_ball_stiffness_near_published_models():
    assert ball_stiffness("6205") == pytest.approx(8.75e9, rel=0.02)


def _hamrock_brewe(bearing, race):
    """Hamrock-Brewe closed forms for the ellipticity, elliptic integrals and the deflection."""
    r11, r12, r21, r22 = contact_curvatures(bearing, race)
    rx = 1.0 / (r11 + r21)  # rolling direction
    ry = 1.0 / (r12 + r22)  # transverse (groove) direction
    alpha = ry / rx
    k = 1.0339 * alpha ** 0.636
    e = 1.0003 + 0.5968 / alpha
    f = 1.5277 + 0.6023 * math.log(alpha)
    b = get_bearing(bearing)
    e_eff = 2.0 / (2.0 * (1 - b.poisson ** 2) / b.youngs_modulus_pa)
    r = 1.0 / (1.0 / rx + 1.0 / ry)
    # delta = F [ (9 / (2 E R)) (Q / (pi k E'))^2 ]^(1/3)  =>  Q = K delta^1.5
    return math.pi * k * e_eff * math.sqrt(2.0 * e * r / 9.0) / f ** 1.5


@pytest.mark.parametrize("name", ["7009C", "7012C", "6205"])
@pytest.mark.parametrize("race", ["inner", "outer"])
def test_hertz_exact_route_agrees_with_hamrock_brewe(name, race):
    assert hertz_coefficient(name, race) == pytest.approx(_hamrock_brewe(name, race), rel=0.03)


def test_ellipticity_solves_the_curvature_difference():
    # the exact route's kappa reproduces F; checked through delta* for a circle (F = 0 -> 1)
    from brsbench.generator.geometry import _curvature_difference, _delta_star

    assert _delta_star(0.0) == 1.0
    for kappa in (1.5, 4.0, 9.0):
        F = _curvature_difference(kappa)
        m = 1 - 1 / kappa ** 2
        ds = (2 * ellipk(m) / math.pi) * (math.pi / (2 * kappa ** 2 * ellipe(m))) ** (1 / 3)
        assert _delta_star(F) == pytest.approx(ds, rel=1e-9)


def test_series_forms():
    ki, ko = hertz_coefficient("7009C", "inner"), hertz_coefficient("7009C", "outer")
    harris = ball_stiffness("7009C", "harris")
    paper = ball_stiffness("7009C", "paper_eq3")
    # each contact deforms by (Q/k)^(2/3): deformations add
    q = 100.0
    assert (q / harris) ** (2 / 3) == pytest.approx((q / ki) ** (2 / 3) + (q / ko) ** (2 / 3))
    assert paper / harris == pytest.approx(1.78, abs=0.05)
    with pytest.raises(ValueError, match="rotor.series"):
        ball_stiffness("7009C", "parallel")


@pytest.mark.parametrize("mm, um", [(0.15, 0.65), (0.3, 2.6), (0.6, 10.4)])
def test_defect_depth(mm, um):
    assert defect_depth_m("7009C", mm) * 1e6 == pytest.approx(um, rel=0.02)
    assert defect_span("7009C", mm) == pytest.approx(2 * math.asin(mm / 8.7))


def test_new_bearing_by_mapping_and_by_file(tmp_path):
    spec = {"name": "6206", "ball_mm": 9.525, "pitch_mm": 46.5, "n_balls": 9,
            "contact_angle_deg": 0.0}
    b = get_bearing(spec)
    f = characteristic_frequencies(b, 1800)
    assert f["bpfo"] == pytest.approx(9 * f["fc"])
    path = tmp_path / "6206.yaml"
    path.write_text("name: '6206'\nball_mm: 9.525\npitch_mm: 46.5\nn_balls: 9\n")
    assert get_bearing(str(path)) == b
    assert np.isfinite(ball_stiffness(b))


@pytest.mark.parametrize("spec, key", [
    ({"name": "x", "ball_mm": 9.0, "n_balls": 9}, "pitch_mm"),
    ({"name": "x", "ball_mm": -1.0, "pitch_mm": 40.0, "n_balls": 9}, "ball_mm"),
    ({"name": "x", "ball_mm": 9.0, "pitch_mm": 40.0, "n_balls": 2}, "n_balls"),
    ({"name": "x", "ball_mm": 9.0, "pitch_mm": 40.0, "n_balls": 30}, "n_balls"),
    ({"name": "x", "ball_mm": 9.0, "pitch_mm": 40.0, "n_balls": 9, "f_i": 0.4}, "f_i"),
    ({"name": "x", "ball_mm": 9.0, "pitch_mm": 40.0, "n_balls": 9, "colour": 1}, "colour"),
    ({"name": "x", "ball_mm": "big", "pitch_mm": 40.0, "n_balls": 9}, "ball_mm"),
])
def test_bad_bearing_is_refused_with_its_key(spec, key):
    with pytest.raises(ValueError, match=key):
        get_bearing(spec, "rotor.rear_bearing")


def test_unknown_bearing_names_the_key_and_the_choices():
    with pytest.raises(ValueError, match=r"rotor.front_bearing.*'XYZ'.*7009C"):
        get_bearing("XYZ", "rotor.front_bearing")
