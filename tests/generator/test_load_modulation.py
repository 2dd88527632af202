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


def _bearing_swing(rotor: dict, node: int, h: int, rpm: float) -> float:
    """The amplitude at ``h f_s`` of node ``node``'s bearing deflection (its journal's vertical
    displacement less its housing's) under a small swing at harmonic ``h`` (r = 0.05), the
    constant weight's record subtracted: it goes with the load the bearing passes on."""
    runs = []
    for lm in ([0.0] * (h - 1) + [0.05], []):
        sim = simulate(speed_rpm=rpm, defect_mm=0.0, clearance_um=5.0, seed=3, settle_s=0.3,
                       duration_s=0.5, sample_rate_hz=12000.0,
                       channels=[f"disp_y{node}", f"disp_yh{node}"],
                       rotor={**rotor, "load_modulation": lm})
        runs.append(sim[f"disp_y{node}"].astype(float) - sim[f"disp_yh{node}"].astype(float))
    d = runs[0] - runs[1]
    t = np.arange(d.size) / 12000.0
    return 2 * abs(np.sum(d * np.exp(-2j * np.pi * h * rpm / 60.0 * t))) / d.size


def test_the_cwru_presets_swing_never_lifts_the_rotor():
    """The CWRU presets draw each of the first four harmonics' depths up to a bound argued in
    docs/model.md section 20: on the softest housings they draw (500 Hz, the lightest
    damping) at the fastest speed, each bearing passes harmonic h on by A_h times what the
    first harmonic gives on the nominal housings (quasi-static: the loads at 30-120 Hz lie
    below every mode), and the unbalance's force takes u of the weight; sum_h high_h A_h + u
    stays under 1, so no draw lifts the rotor off its bearings' load zone."""
    from hydra import compose, initialize_config_module
    from omegaconf import OmegaConf

    from brsbench.config import register_configs

    register_configs()
    with initialize_config_module(config_module="brsbench.conf", version_base="1.3"):
        cfgs = {p: OmegaConf.to_container(compose(config_name="generate", overrides=[
            f"dataset={p}", "out_dir=unused"]), resolve=True)
            for p in ("cwru", "cwru_fe", "cwru_history")}
    cfg = cfgs["cwru"]
    rpm = max(cfg["sweep"]["speed_rpm"])
    freqs = [r for r in cfg["randomize"] if r["key"].endswith(("freq_x_hz", "freq_y_hz"))]
    zetas = [r for r in cfg["randomize"] if ".zeta_" in r["key"]]
    soft = {"freq_x_hz": min(r["low"] for r in freqs), "freq_y_hz": min(r["low"] for r in freqs),
            "zeta_x": min(r["low"] for r in zetas), "zeta_y": min(r["low"] for r in zetas)}
    rotor = {k: v for k, v in cfg["rotor"].items() if k != "load_modulation"}
    soft_rotor = {**rotor, "front_housing": soft, "rear_housing": soft}
    m = np.asarray(rotor["masses_kg"])
    u = m[[0, 2, 4]].sum() * rotor["e_um"] * 1e-6 * (2 * np.pi * rpm / 60) ** 2 / (m.sum() * 9.81)
    assert 0.05 < u < 0.07
    for node in (2, 4):  # the fan-end and the drive-end bearing
        ref = _bearing_swing(rotor, node, 1, rpm)
        gains = np.array([_bearing_swing(soft_rotor, node, h, rpm) / ref for h in (1, 2, 3, 4)])
        assert np.all(gains > 0.9) and gains[3] > gains[0]  # a mode above lifts the fourth
        for name, c in cfgs.items():
            highs = [r["high"] for r in c["randomize"]
                     if r["key"].startswith("rotor.load_modulation")]
            assert len(highs) == 4, name
            assert float(np.dot(highs, gains)) + u < 1.0, (name, node, gains)
