"""The rotor's load swinging with the shaft (``rotor.load_modulation``, docs/model.md section
20): off bit for bit, the impacts it modulates, the kernel's partial evaluation, refusals."""

import numpy as np
import pytest

from brsbench.config import RotorConfig, SimulateConfig, load
from brsbench.errors import UserError
from brsbench.generator import _kernels as K
from brsbench.generator import characteristic_frequencies, get_bearing, simulate
from brsbench.generator.simulate import case_draws, load_phases, pack_params
from brsbench.analysis.spectra import envelope_spectrum

FS = 25600.0
CASE = dict(speed_rpm=6000.0, defect_mm=0.3, clearance_um=1.0, seed=2, settle_s=0.05,
            sample_rate_hz=FS, defect_location="outer")


def _params(**rotor):
    cfg = load(SimulateConfig, {"speed_rpm": 6000.0, "defect_mm": 0.3, "seed": 2,
                                "rotor": rotor})
    brg = get_bearing("7012C"), get_bearing("7009C")
    return pack_params(cfg, *brg, case_draws(2))


def test_no_swing_is_the_paper_s_constant_weight_bit_for_bit():
    base = _params()
    assert np.array_equal(_params(load_modulation=[0.0, 0.0]), base)
    assert base[K.P_LOAD_N] == 0
    on = _params(load_modulation=[0.25, 0.0, 0.5])
    assert on[K.P_LOAD_N] == 3
    # only the swing's entries move; each harmonic's pair is r_h (cos, sin) of its phase
    assert np.array_equal(np.delete(on, np.r_[K.P_LOAD_N:K.N_PARAMS]),
                          np.delete(base, np.r_[K.P_LOAD_N:K.N_PARAMS]))
    phi = load_phases(2, 3)
    pairs = on[K.P_LOAD:K.P_LOAD + 6].reshape(3, 2)
    assert np.allclose(pairs, np.array([0.25, 0.0, 0.5])[:, None]
                       * np.stack([np.cos(phi), np.sin(phi)], 1), rtol=0, atol=1e-15)
    a = simulate(**CASE, duration_s=0.05, channels=["acc_y4"])
    b = simulate(**CASE, duration_s=0.05, channels=["acc_y4"], rotor={"load_modulation": [0.0]})
    assert np.array_equal(a.signals, b.signals)


def test_a_swing_at_twice_the_shaft_speed_modulates_an_outer_race_defect_s_impacts():
    """A fixed outer-race pit's impacts grow and shrink with the load the ball brings to it:
    the load swinging by r at 2 fs puts sidebands at BPFO -+ 2 fs, each near r / 2 of the BPFO
    line (amplitude modulation), where a constant weight leaves none."""
    cf = characteristic_frequencies(get_bearing("7009C"), 6000.0)
    heights = {}
    for r in (0.0, 0.4):
        sim = simulate(**CASE, duration_s=1.0, channels=["acc_y4"],
                       rotor={"load_modulation": [0.0, r]})
        f, env = envelope_spectrum(sim["acc_y4"].astype(np.float64), FS, (3000.0, 10000.0))

        def line(f0):
            return env[np.abs(f - f0) < 1.5].max()

        bp = line(cf["bpfo"])
        heights[r] = [line(cf["bpfo"] - 2 * cf["fs"]) / bp, line(cf["bpfo"] + 2 * cf["fs"]) / bp]
    assert max(heights[0.0]) < 0.02
    for side in heights[0.4]:
        assert 0.5 * 0.2 < side < 1.5 * 0.2


def test_the_swing_reaches_every_node_whatever_the_recorded_channels():
    """The recording evaluates only what its channels need (docs/model.md section 16): a
    journal's acceleration alone (node 2, no unbalance node) still carries the swing."""
    kw = dict(CASE, duration_s=0.03, rotor={"load_modulation": [0.3, 0.2]})
    alone = simulate(**kw, channels=["acc_y2"])
    both = simulate(**kw, channels=["acc_x1", "acc_y2"])
    assert np.array_equal(alone["acc_y2"], both["acc_y2"])
    still = simulate(**dict(kw, rotor={}), channels=["acc_y2"])
    assert np.abs(alone["acc_y2"] - still["acc_y2"]).max() > 1e-3 * np.abs(still["acc_y2"]).max()


def test_refusals_name_the_key():
    with pytest.raises(UserError, match=r"rotor.load_modulation.*at most 8"):
        _params(load_modulation=[0.1] * 9)
    with pytest.raises(UserError, match="load_modulation"):
        load(RotorConfig, {"load_modulation": [-0.1]})
    with pytest.raises(UserError, match="load_modulation"):
        load(RotorConfig, {"load_modulation": [1.5]})


def test_the_dataset_hash_moves_only_with_a_swing(tmp_path):
    from brsbench.config import GenerateConfig
    from brsbench.datasets.write import dataset_hash

    base = dict(name="t", sweep={"speed_rpm": [6000.0], "defect_mm": [0.0, 0.3]})
    h0 = dataset_hash(load(GenerateConfig, base))
    assert dataset_hash(load(GenerateConfig, {**base, "rotor": {"load_modulation": [0.0]}})) == h0
    assert dataset_hash(load(GenerateConfig, {**base, "rotor": {"load_modulation": [0.2]}})) != h0
    drawn = {**base, "rotor": {"load_modulation": [0.0]},
             "randomize": [{"key": "rotor.load_modulation[0]", "low": 0.0, "high": 0.25}]}
    assert dataset_hash(load(GenerateConfig, drawn)) != h0


def test_refinement_moves_rms_and_the_sideband_by_under_one_percent():
    from refinement import assert_refinement_within_one_percent

    cf = characteristic_frequencies(get_bearing("7009C"), 6000.0)

    def measure(**integrator):
        sim = simulate(**CASE, duration_s=0.5, channels=["acc_y4"],
                       rotor={"load_modulation": [0.0, 0.4]}, integrator=integrator)
        x = sim["acc_y4"].astype(np.float64)
        f, env = envelope_spectrum(x, FS, (3000.0, 10000.0))
        return x.std(), env[np.abs(f - (cf["bpfo"] - 2 * cf["fs"])) < 2.5].max()

    assert_refinement_within_one_percent(measure)
