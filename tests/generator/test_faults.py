"""Race defects and the rough profile (docs/model.md section 14): their closed forms (the Hertz
contact's half-width, the contact average of the pit, the floor's RMS, the passes' offsets),
their lines (BPFO; BPFI with its shaft sidebands), and their convergence under refinement.
The kernels against the independent scipy implementation: tests/generator/test_oracle.py."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from brsbench.analysis.spectra import (ENVELOPE_BAND_HZ, envelope_spectrum, line_prominence,
                                       peak_near)
from brsbench.config import SimulateConfig, load
from brsbench.generator import _kernels as K
from brsbench.generator import simulate
from brsbench.generator.geometry import (ball_stiffness, contact_curvatures,
                                         contact_half_width, get_bearing,
                                         half_width_per_root_approach)
from brsbench.generator.simulate import prepare
from refinement import assert_refinement_within_one_percent

ROUGH = dict(profile="rough", roughness_um=0.5, jitter_pct=2.0)


def _params(**kw):
    return prepare(load(SimulateConfig, {"speed_rpm": 4000.0, "defect_mm": 0.4, **kw})).params


# ----------------------------------------------------------------------------- closed forms


@pytest.mark.parametrize("bearing", ["7009C", "6205", "7012C"])
@pytest.mark.parametrize("race", ["inner", "outer"])
def test_the_contact_half_width_is_hertz(bearing, race):
    """Against Hamrock and Brewe's closed-form approximation (J. Lubr. Technol. 105 (1983)
    171-177: kappa = (Ry/Rx)^(2/pi), E = 1 + (pi/2 - 1) Rx/Ry, b = (6 E W R / (pi kappa
    E'))^(1/3)), accurate to about 1 % at these conformities; and b grows as the load's cube
    root."""
    r11, r12, r21, r22 = contact_curvatures(bearing, race)
    rx, ry, rr = 1 / (r11 + r21), 1 / (r12 + r22), 1 / (r11 + r12 + r21 + r22)
    b = get_bearing(bearing)
    e_prime = b.youngs_modulus_pa / (1 - b.poisson ** 2)
    kappa = (ry / rx) ** (2 / math.pi)
    ell = 1 + (math.pi / 2 - 1) * rx / ry
    for load_n in (50.0, 800.0, 5000.0):
        want = (6 * ell * load_n * rr / (math.pi * kappa * e_prime)) ** (1 / 3)
        assert contact_half_width(bearing, race, load_n) == pytest.approx(want, rel=0.02)
    assert contact_half_width(bearing, race, 8000.0) == pytest.approx(
        2 * contact_half_width(bearing, race, 1000.0), rel=1e-12)
    # at the ball's approach delta the load is k_n delta^1.5: b = c sqrt(delta)
    delta = 3e-6
    c = half_width_per_root_approach(bearing, race)
    assert c * math.sqrt(delta) == pytest.approx(
        contact_half_width(bearing, race, ball_stiffness(bearing) * delta ** 1.5), rel=1e-12)


def _pit(a, p):
    tr, r = p[K.P_DEF_TR], p[K.P_DEF_R]
    if not 0 < a < tr:
        return 0.0
    return r * (1 - math.cos(min(a, tr - a)))


def _floor(a, p):
    tr = p[K.P_DEF_TR]
    if not 0 < a < tr:
        return 0.0
    acc = sum(math.cos(p[K.P_DEF_ROUGH + 2 * i] * a + p[K.P_DEF_ROUGH + 2 * i + 1])
              for i in range(K.N_ROUGH))
    return p[K.P_DEF_SIGMA] * acc * math.sin(math.pi * a / tr) ** 2


@pytest.mark.parametrize("roughness_um", [0.0, 1.0])
def test_the_rough_profile_is_the_pit_averaged_over_the_contact(roughness_um):
    p = _params(defect_model=dict(profile="rough", roughness_um=roughness_um))
    tr = p[K.P_DEF_TR]
    for beta in (0.05 * tr, 0.5 * tr, 2.0 * tr):
        for a in np.linspace(-beta - 0.1 * tr, tr + beta + 0.1 * tr, 23):
            pts = [x for x in (0.0, tr / 2, tr) if a - beta < x < a + beta]
            want, _ = quad(lambda s: _pit(s, p) + _floor(s, p), a - beta, a + beta,
                           points=pts or None, epsabs=1e-16, epsrel=1e-11, limit=200)
            want = max(want / (2 * beta), 0.0)
            got = K.rough_depth(a, beta, p)
            assert got == pytest.approx(want, rel=1e-7, abs=1e-15 * p[K.P_DEF_R])
    # a point contact sees the pit itself: eq. 1 where the floor is smooth
    q = _params(defect_model=dict(profile="rough", roughness_um=0.0))
    for a in np.linspace(0.01, 0.99, 9) * tr:
        assert K.rough_depth(a, 0.0, q) == pytest.approx(_pit(a, q), rel=1e-12)
    # a contact as wide as the pit reaches a third of its depth (the average of eq. 1's
    # nearly parabolic path, two arcs meeting at the middle, over its own width), a contact
    # twice as wide a sixth
    deepest = _pit(tr / 2, q)
    assert K.rough_depth(tr / 2, tr / 2, q) == pytest.approx(deepest / 3, rel=0.01)
    assert K.rough_depth(tr / 2, tr, q) == pytest.approx(deepest / 6, rel=0.01)


def test_the_floor_has_the_configured_rms_and_is_drawn_from_the_seed():
    mids = []
    for seed in range(400):
        p = _params(seed=seed, defect_model=dict(profile="rough", roughness_um=2.0))
        mids.append(_floor(p[K.P_DEF_TR] / 2, p))
    assert np.std(mids) == pytest.approx(2e-6, rel=0.1)
    a, b = _params(seed=1, defect_model=ROUGH), _params(seed=2, defect_model=ROUGH)
    sl = slice(K.P_DEF_ROUGH, K.P_DEF_ROUGH + 2 * K.N_ROUGH)  # the floor's terms alone
    assert not np.array_equal(a[sl], b[sl])
    assert np.array_equal(a, _params(seed=1, defect_model=ROUGH))
    # the draws of section 14 leave every earlier draw where it was
    assert np.array_equal(a[:K.P_DEF_PROFILE], _params(seed=1)[:K.P_DEF_PROFILE])


def test_the_passes_start_offsets_have_the_configured_rms():
    p = _params(defect_model=dict(profile="rough", jitter_pct=4.0))
    off = np.array([K.pass_offset(k, p) for k in range(20_000)])
    assert off.std() == pytest.approx(0.04 * math.pi, rel=0.03)
    assert abs(off.mean()) < 0.05 * off.std()
    assert np.abs(off).max() <= math.sqrt(3) * 0.04 * math.pi
    assert abs(np.corrcoef(off[1:], off[:-1])[0, 1]) < 0.03  # independent from pass to pass
    # and an offset pass is where the excitation is: nothing before its start
    k = 40
    start = k * math.pi + K.pass_offset(k, p)
    t = (start - p[K.P_DEF_PHI0]) / p[K.P_DEF_WB]
    j, _, a, beta = K.defect_contact(t - 1e-7, p)
    assert K.rough_depth(a, 0.0, p) == 0.0 and a < 0
    j, _, a, beta = K.defect_contact(t + 0.3 * p[K.P_DEF_TR] / p[K.P_DEF_WB], p)
    assert j == 0 and K.rough_depth(a, 0.0, p) > 0


@pytest.mark.parametrize("location", ["outer", "inner"])
def test_a_race_defects_passes_are_jittered_by_a_share_of_the_ball_spacing(location):
    """A rough race defect: each ball's pass over the pit starts late or early by a random
    share of the ball spacing (RMS jitter_pct; slip of the cage and balls, as for a ball
    defect): the ball in the pit at the pass's nominal start is not yet (or already) in it,
    and the pass times between successive balls spread accordingly."""
    p = _params(defect_location=location, defect_model=dict(profile="rough", jitter_pct=2.0))
    per_a = p[K.P_DEF_RPER] * p[K.P_DEF_RSCALE]  # a ball spacing in the window coordinate
    z = int(p[K.P_BRG + K.BLOCK + K.B_Z])
    off = np.array([K.pass_offset(k, p) for k in range(20_000)])
    assert off.std() == pytest.approx(0.02 * per_a, rel=0.03)
    # pass k's window starts at its offset: nothing just before it, the pit just after
    chi0, rate = p[K.P_DEF_RPH0], p[K.P_DEF_RRATE]
    for k in (30, 31, 57):
        start = (k * p[K.P_DEF_RPER] + K.pass_offset(k, p) / p[K.P_DEF_RSCALE] - chi0) / rate
        step = 1e-7 * rate * p[K.P_DEF_RSCALE]  # 0.1 us of the pass in the coordinate
        _, _, a, _ = K.defect_contact(start - 1e-7, p)
        assert a == pytest.approx(-step, rel=1e-3) and K.rough_depth(a, 0.0, p) == 0.0
        j, _, a, _ = K.defect_contact(start + 1e-7, p)
        assert a == pytest.approx(step, rel=1e-3)
        assert j == (k % z if location == "inner" else (-k) % z)
    # without jitter the passes are where they were
    q = _params(defect_location=location, defect_model=dict(profile="rough", jitter_pct=0.0))
    assert K.pass_offset(30, q) == 0.0


def test_the_options_off_leave_the_paper_model_bit_for_bit():
    kw = dict(speed_rpm=4000.0, defect_mm=0.4, duration_s=0.05, settle_s=0.05)
    paper = simulate(**kw).signals
    # the section-14 keys set but unused (profile paper, location ball)
    same = simulate(**kw, defect_location="ball",
                    defect_model=dict(roughness_um=7.0, roughness_corr_um=9.0, jitter_pct=5.0,
                                      outer_angle_deg=30.0)).signals
    assert np.array_equal(paper, same)


@pytest.mark.parametrize("location", ["outer", "inner"])
def test_a_race_defect_meets_each_ball_in_turn(location):
    """Over one cage turn (outer) or one turn relative to the cage (inner), every ball of the
    bearing passes the defect once."""
    p = _params(defect_location=location)
    z = int(p[K.P_BRG + K.BLOCK + K.B_Z])
    rate = p[K.P_DEF_RRATE]
    ts = np.linspace(0.1, 0.1 + 2 * math.pi / rate, 200_000)
    hit = [K.defect_contact(t, p)[0] for t in ts if K.defect_contact(t, p)[1] > 0]
    order = [b for i, b in enumerate(hit) if i == 0 or b != hit[i - 1]]
    assert sorted(set(order)) == list(range(z))
    assert len(order) in (z, z + 1)
    # the passes follow each other ball by ball, backwards or forwards with the location
    step = (order[1] - order[0]) % z
    assert step == (1 if location == "inner" else z - 1)


def test_an_inner_defect_starts_at_an_angle_from_the_seed():
    a = _params(defect_location="inner", seed=1)
    b = _params(defect_location="inner", seed=2)
    assert a[K.P_DEF_RPH0] != b[K.P_DEF_RPH0]
    assert np.array_equal(a, _params(defect_location="inner", seed=1))


def test_the_outer_defect_sits_at_its_angle():
    p = _params(defect_location="outer", defect_model=dict(outer_angle_deg=-90.0))
    q = _params(defect_location="outer", defect_model=dict(outer_angle_deg=0.0))
    # turning the defect by 90 degrees moves every pass by a quarter turn of the cage
    dt = (q[K.P_DEF_RPH0] - p[K.P_DEF_RPH0]) / p[K.P_DEF_RRATE]
    assert dt * p[K.P_DEF_RRATE] == pytest.approx(-math.pi / 2, rel=1e-12)


# ----------------------------------------------------------------------------- lines


@pytest.fixture(scope="module")
def race_records():
    kw = dict(speed_rpm=4000.0, defect_mm=0.3, seed=7, duration_s=1.0, channels=["acc_y4"])
    return {loc: simulate(**kw, defect_location=loc) for loc in ("outer", "inner")}


def _within_one_bin(freqs, amp, f0):
    fp, _ = peak_near(freqs, amp, f0, search_bins=1)
    return abs(fp - f0) <= freqs[1] - freqs[0]


def test_an_outer_race_defect_shows_bpfo_and_its_harmonics(race_records):
    sim = race_records["outer"]
    f = sim.frequencies
    freqs, env = envelope_spectrum(sim["acc_y4"], sim.sample_rate_hz, ENVELOPE_BAND_HZ)
    for name, f0 in (("bpfo", f["bpfo"]), ("2 bpfo", 2 * f["bpfo"]), ("3 bpfo", 3 * f["bpfo"])):
        assert _within_one_bin(freqs, env, f0), name
        assert line_prominence(freqs, env, f0) > 10.0, name


def test_an_inner_race_defect_shows_bpfi_with_shaft_sidebands(race_records):
    sim = race_records["inner"]
    f = sim.frequencies
    freqs, env = envelope_spectrum(sim["acc_y4"], sim.sample_rate_hz, ENVELOPE_BAND_HZ)
    # the defect turns through the load zone once per shaft turn: the impacts are modulated at
    # fs, so the envelope shows fs and BPFI with sidebands at +-fs
    for name, f0 in (("fs", f["fs"]), ("bpfi", f["bpfi"]), ("bpfi-fs", f["bpfi"] - f["fs"]),
                     ("bpfi+fs", f["bpfi"] + f["fs"])):
        assert _within_one_bin(freqs, env, f0), name
        assert line_prominence(freqs, env, f0) > 10.0, name


# ----------------------------------------------------------------------------- refinement


@pytest.mark.parametrize("location, model, line", [
    ("ball", ROUGH, "fb"),
    ("outer", dict(profile="paper"), "bpfo"),
    ("outer", ROUGH, "bpfo"),
    ("inner", dict(profile="rough", roughness_um=1.0), "bpfi"),
])
def test_refinement_moves_rms_and_the_line_by_under_one_percent(location, model, line):
    def measure(**integrator):
        s = simulate(speed_rpm=4000.0, defect_mm=0.4, seed=3, duration_s=0.25, settle_s=0.1,
                     channels=["acc_y4"], defect_location=location, defect_model=model,
                     integrator=integrator)
        x = s["acc_y4"].astype(float)
        freqs, env = envelope_spectrum(x, s.sample_rate_hz, ENVELOPE_BAND_HZ)
        return x.std(), peak_near(freqs, env, s.frequencies[line], search_bins=2)[1]

    assert_refinement_within_one_percent(measure)


def test_a_race_pit_wider_than_half_the_ball_spacing_is_refused():
    from brsbench.errors import UserError
    from brsbench.generator.geometry import get_bearing, raceway_radius_m

    b = get_bearing("7009C")
    half = math.pi * raceway_radius_m(b, "inner") / b.n_balls * 1e3  # mm
    assert half < b.ball_mm  # the 7009C's inner race: narrower than a ball, so the check bites
    with pytest.raises(UserError, match=r"defect_mm.*half the balls' spacing on the inner race"):
        simulate(speed_rpm=4000.0, defect_mm=1.01 * half, defect_location="inner",
                 duration_s=0.01)
    simulate(speed_rpm=4000.0, defect_mm=0.99 * half, defect_location="inner",
             duration_s=0.01, settle_s=0.0)


def test_a_race_defect_builds_no_wander_table_and_reads_none():
    p = _params(defect_location="outer", defect_model=dict(contact_share=0.3))
    assert K.with_gate_table(p, 0.0, 1.0).shape == p.shape  # no table appended
    ball = _params(defect_model=dict(contact_share=0.3))
    assert K.with_gate_table(ball, 0.0, 1.0).shape[0] > ball.shape[0]  # a ball's has one
    on = simulate(speed_rpm=4000.0, defect_mm=0.4, duration_s=0.05, settle_s=0.02,
                  defect_location="outer", defect_model=dict(contact_share=0.3)).signals
    off = simulate(speed_rpm=4000.0, defect_mm=0.4, duration_s=0.05, settle_s=0.02,
                   defect_location="outer").signals
    assert np.array_equal(on, off)
