"""Does the public API take every documented form of input, and refuse bad input clearly?"""

import math

import numpy as np
import pytest
from omegaconf import OmegaConf

from brsbench.config import IntegratorConfig, RotorConfig, SimulateConfig
from brsbench.generator import SimulationError, resolve_config, simulate, simulate_batch

SHORT = dict(duration_s=0.02, settle_s=0.01)


def test_result_shape_and_metadata():
    sim = simulate(speed_rpm=5000, defect_mm=0.2, channels=("acc_y4", "vel_x2", "disp_y1"),
                   sample_rate_hz=12800.0, **SHORT)
    assert sim.signals.shape == (3, 256) and sim.signals.dtype == np.float32
    assert sim.signals.flags.c_contiguous
    assert sim.channels == ("acc_y4", "vel_x2", "disp_y1")
    assert sim.sample_rate_hz == 12800.0
    assert sim.params["speed_rpm"] == 5000 and sim.params["defect_mm"] == 0.2
    assert sim.params["defect"] is True
    assert 0 <= sim.params["phi0"] < 2 * math.pi
    assert sim.frequencies["fs"] == pytest.approx(5000 / 60)
    assert sim.config["rotor"]["rear_bearing"] == "7009C"
    assert sim.t[1] == pytest.approx(1 / 12800)
    np.testing.assert_array_equal(sim["vel_x2"], sim.signals[1])
    with pytest.raises(KeyError, match="acc_x9"):
        sim["acc_x9"]
    # the static sag of node 1 (disp_y1) is about -2.5 um
    assert sim["disp_y1"].mean() == pytest.approx(-2.5e-6, rel=0.1)


def test_config_forms_agree():
    kw = dict(speed_rpm=4500.0, defect_mm=0.3, seed=5, **SHORT)
    a = simulate(**kw)
    b = simulate(SimulateConfig(**kw))
    c = simulate(OmegaConf.create(kw))
    d = simulate(dict(kw, speed_rpm=1000.0), speed_rpm=4500.0)  # keywords override the config
    for other in (b, c, d):
        assert other.signals.tobytes() == a.signals.tobytes()


def test_rotor_and_integrator_as_mappings_or_dataclasses():
    a = simulate(rotor={"c_n": 800.0}, integrator={"method": "rk4"}, **SHORT)
    b = simulate(rotor=RotorConfig(c_n=800.0), integrator=IntegratorConfig(method="rk4"), **SHORT)
    assert a.signals.tobytes() == b.signals.tobytes()
    assert a.config["rotor"]["c_n"] == 800.0
    assert not np.array_equal(a.signals, simulate(**SHORT).signals)


def test_inline_bearing_mapping():
    bearing = {"name": "my7009", "ball_mm": 8.7, "inner_raceway_mm": 51.3,
               "outer_raceway_mm": 68.8, "contact_angle_deg": 15.0, "n_balls": 17}
    a = simulate(rotor={"rear_bearing": bearing}, **SHORT)
    b = simulate(**SHORT)
    assert a.signals.tobytes() == b.signals.tobytes()


@pytest.mark.parametrize("kwargs, key", [
    (dict(speed_rpm=0.0), "speed_rpm"),
    (dict(speed_rpm=-100.0), "speed_rpm"),
    (dict(speed_rpm=float("nan")), "speed_rpm"),
    (dict(speed_rpm=float("inf")), "speed_rpm"),
    (dict(defect_mm=8.7), "defect_mm"),
    (dict(defect_mm=-0.1), "defect_mm"),
    (dict(defect_mm=float("nan")), "defect_mm"),
    (dict(clearance_um=-1.0), "clearance_um"),
    (dict(clearance_um=float("nan")), "clearance_um"),
    (dict(snr_db=float("nan")), "snr_db"),
    (dict(sample_rate_hz=0.0), "sample_rate_hz"),
    (dict(sample_rate_hz=-25600.0), "sample_rate_hz"),
    (dict(sample_rate_hz=float("nan")), "sample_rate_hz"),
    (dict(duration_s=0.0), "duration_s"),
    (dict(settle_s=-1.0), "settle_s"),
    (dict(oversample=0), "oversample"),
    (dict(seed=-1), "seed"),
    (dict(channels=["acc_z4"]), "channels"),
    (dict(channels=["acc_y6"]), "channels"),
    (dict(channels=[]), "channels"),
    (dict(channels=["acc_y4", "acc_y4"]), "channels"),
    (dict(rotor={"rear_bearing": "7009X"}), "rotor.rear_bearing"),
    (dict(rotor={"front_bearing": "nope.yaml"}), "rotor.front_bearing"),
    (dict(rotor={"masses_kg": [1.0, 2.0, float("nan"), 1.0, 1.0]}), "rotor.masses_kg"),
    (dict(rotor={"masses_kg": [1.0, 2.0]}), "rotor.masses_kg"),
    (dict(rotor={"k23": 0.0}), "rotor.k23"),
    (dict(rotor={"c_n": float("nan")}), "rotor.c_n"),
    (dict(rotor={"e_um": -5.0}), "rotor.e_um"),
    (dict(speed_rpm=60000.0), "speed_rpm"),
    (dict(clearance_um=80.0), "clearance_um"),
    (dict(snr_db=float("-inf")), "snr_db"),
    (dict(rotor={"masses_kg": [1.5, 2.0, 4.0, 1.5, 1e6]}), "rotor.masses_kg[4]"),
    (dict(slip_pct=25.0), "slip_pct"),
    (dict(seed=1.5), "seed"),
    (dict(oversample="four"), "oversample"),
    (dict(rotor={"defect_bearing": "middle"}), "rotor.defect_bearing"),
    (dict(rotor={"series": "parallel"}), "rotor.series"),
    (dict(integrator={"method": "euler"}), "integrator.method"),
    (dict(integrator={"rtol": 0.0}), "integrator.rtol"),
    (dict(integrator={"substeps": 0}), "integrator.substeps"),
    (dict(speed_rpm="fast"), "speed_rpm"),
    (dict(rotor={"colour": "red"}), "rotor.colour"),
    (dict(speed=4000), "speed"),
])
def test_bad_input_names_the_key(kwargs, key):
    with pytest.raises(ValueError) as info:
        simulate(**{**SHORT, **kwargs})
    msg = str(info.value)
    assert msg.startswith(key) or f"{key} = " in msg or f"[{key!r}]" in msg, msg
    if "is not a key" in msg:  # a misspelt key: the message lists the right ones
        assert "the keys are" in msg
    else:  # the value it got, what was expected, then the fix after a semicolon
        assert " must " in msg or " is not " in msg, msg
        assert "got " in msg or "; " in msg, msg
        assert "; " in msg, msg


def test_numbers_as_strings_are_numbers():
    a = simulate(speed_rpm="4500", seed="3", **SHORT)
    b = simulate(speed_rpm=4500.0, seed=3, **SHORT)
    assert a.signals.tobytes() == b.signals.tobytes() and a.config == b.config


def test_error_says_what_was_expected_and_the_fix():
    with pytest.raises(ValueError) as info:
        simulate(defect_mm=9.0)
    msg = str(info.value)
    assert "9.0" in msg and "[0, 8.7)" in msg and "ball diameter" in msg
    with pytest.raises(ValueError, match=r"<disp\|vel\|acc>_<x\|y>"):
        simulate(channels=["accel_y4"])


def test_resolve_config_validates_without_simulating():
    cfg = resolve_config(speed_rpm=3000.0, integrator={"method": "rk4"})
    assert isinstance(cfg, SimulateConfig) and cfg.integrator.method == "rk4"
    with pytest.raises(ValueError, match="clearance_um"):
        resolve_config(clearance_um=-2.0)


def test_failed_integration_names_case_seed_and_parameters():
    with pytest.raises(SimulationError) as info:
        simulate(speed_rpm=7000.0, seed=42, integrator={"max_steps": 50}, **SHORT)
    msg = str(info.value)
    assert "seed=42" in msg and "speed_rpm=7000" in msg and "max_steps" in msg


def test_diverging_rotor_is_reported():
    # 5 mm of unbalance at 40,000 rpm drives the journals out of their bearings
    with pytest.raises(SimulationError, match=r"left its bearings|NaN|step size"):
        simulate(speed_rpm=40000.0, rotor={"e_um": 5000.0}, seed=9, **SHORT)


def test_batch_names_the_failing_case():
    cases = [dict(seed=1), dict(seed=2, rotor={"e_um": 5000.0}, speed_rpm=40000.0)]
    with pytest.raises(SimulationError, match=r"case 1 \(seed=2"):
        simulate_batch(cases, **SHORT)
    with pytest.raises(ValueError, match=r"cases\[0\].*duration_s"):
        simulate_batch([dict(duration_s=1.0)], **SHORT)
    with pytest.raises(ValueError, match=r"cases\[1\]\.speed_rpm"):
        simulate_batch([dict(seed=1), dict(speed_rpm=-5.0)], **SHORT)
    assert simulate_batch([], **SHORT) == []
