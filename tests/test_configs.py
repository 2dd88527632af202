"""Does every shipped config compose, match its schema, and run?"""

import dataclasses
from importlib import resources

import pytest
import yaml
from hydra import compose, initialize_config_module
from omegaconf import OmegaConf

from brsbench.config import (BenchConfig, BifurcationConfig, GenerateConfig, IntegratorConfig,
                             NoiseConfig, RotorConfig, SimulateAppConfig, SweepConfig,
                             register_configs)
from brsbench.generator import bearing_names, get_bearing, simulate


@pytest.fixture(scope="module", autouse=True)
def _schemas():
    register_configs()


def _compose(overrides=()):
    with initialize_config_module(config_module="brsbench.conf", version_base="1.3"):
        return compose(config_name="simulate", overrides=list(overrides))


def _group(name):
    root = resources.files("brsbench.conf") / name
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".yaml"))


def test_simulate_composes_and_runs():
    cfg = _compose(["duration_s=0.02", "settle_s=0.01"])
    conf = OmegaConf.to_container(cfg, resolve=True)
    conf.pop("out")
    sim = simulate(conf)
    assert sim.signals.shape == (2, 512)


@pytest.mark.parametrize("integrator", _group("integrator"))
def test_every_integrator_composes(integrator):
    cfg = _compose([f"integrator={integrator}", "duration_s=0.01", "settle_s=0.005"])
    assert cfg.integrator.method == integrator
    conf = OmegaConf.to_container(cfg, resolve=True)
    conf.pop("out")
    assert simulate(conf).stats["steps"] > 0


@pytest.mark.parametrize("rotor", _group("rotor"))
def test_every_rotor_composes(rotor):
    cfg = _compose([f"rotor={rotor}"])
    get_bearing(cfg.rotor.front_bearing)
    get_bearing(cfg.rotor.rear_bearing)


_SCHEMAS = {"rotor": RotorConfig, "integrator": IntegratorConfig, "sweep": SweepConfig,
            "noise": NoiseConfig, "simulate.yaml": SimulateAppConfig,
            "generate.yaml": GenerateConfig, "bifurcation.yaml": BifurcationConfig,
            "bench.yaml": BenchConfig}


def _yaml_files():
    root = resources.files("brsbench.conf")
    for name, cls in _SCHEMAS.items():
        paths = [root / name] if name.endswith(".yaml") else \
            [p for p in (root / name).iterdir() if p.name.endswith(".yaml")]
        for p in paths:
            yield p, cls


def _repeats(data: dict, default: dict, where: str = "") -> list[str]:
    out = []
    for key, value in data.items():
        if key in ("defaults", "hydra") or key not in default:
            continue
        if isinstance(value, dict) and isinstance(default[key], dict):
            out += _repeats(value, default[key], f"{where}{key}.")
        elif value == default[key]:
            out.append(f"{where}{key}")
    return out


@pytest.mark.parametrize("path, cls", list(_yaml_files()), ids=lambda x: getattr(x, "name", ""))
def test_no_yaml_file_repeats_a_schema_default(path, cls):
    # the dataclasses are the one source of truth: a YAML file holds overrides only
    data = yaml.safe_load(path.read_text()) or {}
    assert _repeats(data, dataclasses.asdict(cls())) == [], path.name


def test_composed_defaults_are_the_schema_defaults():
    cfg = _compose()
    assert OmegaConf.to_container(cfg) == dataclasses.asdict(SimulateAppConfig())
    with initialize_config_module(config_module="brsbench.conf", version_base="1.3"):
        bif = compose(config_name="bifurcation", overrides=["out_dir=unused"])
    assert OmegaConf.to_container(bif) == dataclasses.asdict(BifurcationConfig(out_dir="unused"))


def test_spellings_of_one_value_are_one_config():
    from brsbench.config import load

    a = load(GenerateConfig, {"sweep": {"speed_rpm": [4000, 6000]}, "seed": "3"})
    b = load(GenerateConfig, {"sweep": {"speed_rpm": [4000.0, "6000"]}, "seed": 3})
    assert a == b and a.sweep.speed_rpm == [4000.0, 6000.0] and a.seed == 3
    assert all(type(v) is float for v in a.sweep.speed_rpm)


@pytest.mark.parametrize("name", bearing_names())
def test_every_bearing_file_loads_and_composes(name):
    text = (resources.files("brsbench.conf") / "bearing" / f"{name}.yaml").read_text()
    assert text.startswith("#")
    data = yaml.safe_load(text)
    assert str(data["name"]) == name
    b = get_bearing(name)
    assert b.n_balls >= 3


def test_override_bearing_by_name():
    cfg = _compose(["rotor.rear_bearing=6205", "defect_mm=0.3", "duration_s=0.02",
                    "settle_s=0.01"])
    conf = OmegaConf.to_container(cfg, resolve=True)
    conf.pop("out")
    sim = simulate(conf)
    assert sim.frequencies["fb"] == pytest.approx(4.7135 * 4000 / 60, rel=1e-3)


def test_typo_in_override_is_refused():
    with pytest.raises(Exception, match="rotor.cn"):
        _compose(["rotor.cn=5"])


def _experiment_files():
    root = resources.files("brsbench.conf")
    files = [p for p in root.iterdir() if p.name.endswith(".yaml")]
    for group in ("sweep", "noise", "dataset"):
        files += [p for p in (root / group).iterdir() if p.name.endswith(".yaml")]
    return files


def test_every_experiment_file_begins_with_its_command():
    files = _experiment_files()
    assert len(files) >= 11
    for p in files:
        head = [ln for ln in p.read_text().splitlines()[:2] if not ln.startswith("# @package")]
        assert head[0].startswith("# brsbench-"), p.name


def _compose_generate(overrides):
    with initialize_config_module(config_module="brsbench.conf", version_base="1.3"):
        return compose(config_name="generate", overrides=["out_dir=unused", *overrides])


@pytest.mark.parametrize("preset", _group("dataset"))
def test_every_dataset_preset_composes_and_validates(preset):
    from brsbench.datasets.write import validate

    cfg, points, snrs = validate(OmegaConf.to_container(
        _compose_generate([f"dataset={preset}"]), resolve=True))
    assert cfg.name == preset
    assert len(points) >= cfg.shard.count
    if preset == "benchmark":
        assert len(points) >= 1000 and cfg.noise.slip_pct > 0
    if preset in ("cwru", "cwru_small", "cwru_edge"):  # the CWRU drive-end conditions
        assert cfg.channels == ["acc_yh4"] and cfg.sensor.channel == "acc_yh4"
        assert cfg.rotor.flexible_housings and cfg.rotor.rear_bearing == "6205"
        assert cfg.sample_rate_hz == 12000.0 and cfg.window == 2048
        assert all(1720.0 <= p.speed_rpm <= 1800.0 for p in points)
        assert {0.0, 0.1778, 0.3556, 0.5334, 0.7112} == {p.defect_mm for p in points}
        keys = {r.key for r in cfg.randomize}
        assert {"rotor.rear_housing.freq_y_hz", "sensor.freq_hz[0]",
                "defect_model.contact_share", "measurement.gain_db"} <= keys
        resonances = [r for r in cfg.randomize if r.key.endswith(("freq_x_hz", "freq_y_hz"))
                      or r.key.startswith("sensor.freq")]
        assert len(resonances) == 6
    if preset == "cwru_edge":  # the preset before section 14, kept for comparison
        assert cfg.defect_model.profile == "edge" and list(cfg.sweep.defect_location) == ["ball"]
        assert all(2000.0 <= r.low < r.high <= 5000.0 for r in resonances)
    if preset in ("cwru", "cwru_small"):
        # section 14's defects in every location, and resonances anywhere in the band the
        # record holds: where a machine's resonances sit is unknown to its user (issue 19)
        assert cfg.defect_model.profile == "rough"
        assert {p.defect_location for p in points} == {"none", "ball", "inner", "outer"}
        assert all(r.low <= 1000.0 and r.high == cfg.sample_rate_hz / 2 for r in resonances)
        assert {"defect_model.roughness_um", "defect_model.jitter_pct",
                "measurement.rolloff_hz", "measurement.tones_sideband_ratio"} <= keys
        assert cfg.measurement.tones_sidebands == 3
    if preset in ("cwru", "cwru_small", "cwru_fe", "cwru_fe_small", "cwru_history"):
        # every mode's damping of the rig drawn as one (docs/model.md section 18)
        damping = {r.key for r in cfg.randomize if r.group == "damping"}
        assert damping == {f"rotor.{h}_housing.zeta_{d}" for h in ("front", "rear")
                           for d in "xy"} | {"sensor.zeta[0]", "sensor.zeta[1]"}
        assert all(r.scale == "log" and (r.low, r.high) == (0.005, 0.1)
                   for r in cfg.randomize if r.group == "damping")
        assert {r.group for r in cfg.randomize} == {None, "damping"}
        # the rotor's load swinging at the shaft's first four harmonics, drawn from a constant
        # weight (docs/model.md section 20); that the highest depths never lift the rotor, with
        # each harmonic's measured gain and the unbalance, is
        # tests/generator/test_load_modulation.py's test_the_cwru_presets_swing_never_lifts_the_rotor
        swing = [r for r in cfg.randomize if r.key.startswith("rotor.load_modulation")]
        assert [r.key for r in swing] == [f"rotor.load_modulation[{h}]" for h in range(4)]
        assert list(cfg.rotor.load_modulation) == [0.0] * 4
        assert all(r.low == 0.0 and r.group is None for r in swing)
    if preset in ("cwru_fe", "cwru_fe_small"):  # the fan-end conditions (282-293)
        assert cfg.channels == ["acc_yh2"] and cfg.sensor.channel == "acc_yh2"
        assert cfg.rotor.defect_bearing == "front" and cfg.rotor.front_bearing == "6203"
        assert cfg.defect_model.profile == "rough"
        assert {0.0, 0.1778, 0.3556, 0.5334} == {p.defect_mm for p in points}
        assert {p.defect_location for p in points} == {"none", "ball"}
        assert all(1720.0 <= p.speed_rpm <= 1800.0 for p in points)
        keys = {r.key for r in cfg.randomize}
        assert {"rotor.front_housing.zeta_y", "sensor.freq_hz[0]",
                "measurement.rolloff_hz", "measurement.tones_sideband_ratio"} <= keys
    if preset == "paper":
        assert {0.15, 0.3, 0.6} <= {p.defect_mm for p in points}
        assert {4000.0, 6000.0} <= {p.speed_rpm for p in points}
        assert max(p.speed_rpm for p in points) == 50000.0


@pytest.mark.parametrize("group", ["sweep", "noise"])
def test_every_sweep_and_noise_option_composes_and_validates(group):
    from brsbench.datasets.write import validate

    for option in _group(group):
        cfg, points, _ = validate(OmegaConf.to_container(
            _compose_generate([f"{group}={option}", "shard.count=2"]), resolve=True))
        drawn = cfg.sweep.drawn
        assert len(points) == (cfg.sweep.n_draws if drawn else 1) * len(cfg.sweep.defect_mm) * \
            (1 if drawn else len(cfg.sweep.speed_rpm) * len(cfg.sweep.clearance_um))


@pytest.mark.parametrize("cls, parts", [
    (SimulateAppConfig, [{"speed_rpm": 3000, "channels": ("acc_y4",),
                          "rotor": {"k12": 5e7, "rear_bearing": {"name": "b", "ball_mm": 9}}}]),
    (SimulateAppConfig, [SimulateAppConfig(), {"seed": 3, "snr_db": float("inf"), "out": None}]),
    (GenerateConfig, [{"out_dir": "x", "sweep": {"speed_rpm": [4000, 6000]},
                       "shard": {"index": 1, "count": 2}, "n_threads": None}]),
    (GenerateConfig, [{"out_dir": "x", "sweep": {"speed_rpm": ["4000", 6000]}, "seed": "2"}]),
])
def test_the_quick_path_and_omegaconf_normalise_alike(cls, parts):
    # load() skips OmegaConf where every value already has its type; it must change nothing
    from brsbench.config import _load_omegaconf, load

    assert load(cls, *parts) == _load_omegaconf(cls, tuple(parts))
