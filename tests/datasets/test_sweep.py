"""Do sweeps enumerate the right simulations, and are bad sweeps refused before simulating?"""

import math

import numpy as np
import pytest

from brsbench.config import GenerateConfig, SweepConfig
from brsbench.datasets import build_points, write_dataset
from brsbench.datasets.sweep import shard_points, sim_seed
from brsbench.datasets.write import to_generate_config


def _cfg(**sweep):
    return to_generate_config(out_dir="unused", sweep=sweep)


def test_grid_is_the_product_with_replicates():
    pts = build_points(_cfg(speed_rpm=[4000, 6000], defect_mm=[0, 0.3], clearance_um=[1, 2],
                            replicates=3))
    assert len(pts) == 2 * 2 * 2 * 3
    assert [p.sim_id for p in pts] == list(range(24))
    combos = {(p.speed_rpm, p.defect_mm, p.clearance_um) for p in pts}
    assert len(combos) == 8
    assert len({p.seed for p in pts}) == 24  # fresh phases for every replicate
    assert all(p.speed_actual_rpm == p.speed_rpm and p.slip_pct == 0 for p in pts)


def test_points_and_seeds_do_not_depend_on_shards():
    cfg = _cfg(speed_rpm=[4000, 6000], replicates=3)
    pts = build_points(cfg)
    assert pts == build_points(cfg)
    assert pts[5].seed == sim_seed(0, 5)
    for count in (1, 3, 4):
        parts = [shard_points(pts, i, count) for i in range(count)]
        assert sorted(p.sim_id for part in parts for p in part) == list(range(len(pts)))


@pytest.mark.parametrize("draw", ["lhs", "random"])
def test_drawn_axes_stay_in_their_ranges(draw):
    cfg = _cfg(speed_rpm=[1000, 12000], clearance_um=[0, 5], defect_mm=[0, 0.3],
               drawn=["speed_rpm", "clearance_um"], draw=draw, n_draws=20)
    pts = build_points(cfg)
    assert len(pts) == 40
    speeds = np.array([p.speed_rpm for p in pts])
    assert speeds.min() >= 1000 and speeds.max() <= 12000
    assert len(set(speeds)) == 20
    if draw == "lhs":  # one draw in each of the 20 strata of every drawn axis
        strata = np.floor((np.unique(speeds) - 1000) / 11000 * 20)
        assert sorted(strata) == list(range(20))


def test_realism_draws_are_labelled():
    cfg = to_generate_config(out_dir="x", noise={"speed_fluctuation_pct": 2.0, "slip_pct": 3.0},
                             sweep={"speed_rpm": [5000], "replicates": 50})
    pts = build_points(cfg)
    dev = np.array([p.speed_actual_rpm / p.speed_rpm - 1 for p in pts])
    slip = np.array([p.slip_pct for p in pts])
    assert np.abs(dev).max() <= 0.02 and dev.std() > 0.005
    assert slip.min() >= 0 and slip.max() <= 3.0 and slip.std() > 0.3


@pytest.mark.parametrize("sweep, key", [
    ({"speed_rpm": [4000, "fast"]}, r"sweep.speed_rpm\[1\]"),
    ({"speed_rpm": [0]}, r"sweep.speed_rpm\[0\]"),
    ({"speed_rpm": [-4000]}, r"sweep.speed_rpm\[0\]"),
    ({"speed_rpm": [float("nan")]}, r"sweep.speed_rpm\[0\]"),
    ({"speed_rpm": []}, r"sweep.speed_rpm is empty"),
    ({"defect_mm": [0, 8.7]}, r"sweep.defect_mm\[1\].*8.7"),
    ({"defect_mm": [0.3, 0.3]}, r"sweep.defect_mm repeats"),
    ({"clearance_um": [-1]}, r"sweep.clearance_um\[0\]"),
    ({"snr_db": [float("nan")]}, r"sweep.snr_db\[0\]"),
    ({"snr_db": []}, r"sweep.snr_db is empty"),
    ({"drawn": ["snr_db"]}, r"sweep.drawn\[0\]"),
    ({"drawn": ["speed_rpm"], "speed_rpm": [1000, 2000, 3000], "n_draws": 4}, r"\[low, high\]"),
    ({"drawn": ["speed_rpm"], "speed_rpm": [1000, 2000]}, r"sweep.n_draws"),
    ({"drawn": ["speed_rpm"], "speed_rpm": [1000, 2000], "n_draws": 3, "draw": "sobol"},
     r"sweep.draw"),
    ({"replicates": 0}, r"sweep.replicates"),
])
def test_bad_sweep_is_refused_before_any_simulation(sweep, key, monkeypatch, tmp_path):
    import brsbench.datasets.write as W

    def boom(*a, **k):
        raise AssertionError("simulated before validating")

    monkeypatch.setattr(W, "simulate_batch", boom)
    with pytest.raises(ValueError, match=key):
        write_dataset(out_dir=str(tmp_path / "ds"), sweep=sweep, progress=False)
    assert not (tmp_path / "ds").exists()


@pytest.mark.parametrize("overrides, key", [
    (dict(window=8), "window"),
    (dict(window=100000), "window"),
    (dict(shard={"count": 0}), "shard.count"),
    (dict(shard={"count": 2, "index": 2}), "shard.index"),
    (dict(shard={"count": 1000}), "shard.count"),
    (dict(channels=["acc_q4"]), "channels"),
    (dict(rotor={"rear_bearing": "nope"}), "rotor.rear_bearing"),
    (dict(noise={"slip_pct": 50.0}), "noise.slip_pct"),
    (dict(speed="fast"), "speed"),
    (dict(out_dir="???"), "out_dir"),
])
def test_bad_settings_are_refused(overrides, key, tmp_path):
    kw = {"out_dir": str(tmp_path / "ds"), "progress": False, **overrides}
    with pytest.raises(ValueError, match=key):
        write_dataset(**kw)


def test_default_yaml_equals_the_schema_defaults():
    # conf/generate.yaml, conf/sweep/grid.yaml and conf/noise/clean.yaml are what users read;
    # the dataclasses are what write_dataset uses from Python: they must agree
    import dataclasses

    from hydra import compose, initialize_config_module
    from omegaconf import OmegaConf

    from brsbench.config import NoiseConfig, register_configs

    register_configs()
    with initialize_config_module(config_module="brsbench.conf", version_base="1.3"):
        cfg = compose(config_name="generate", overrides=["out_dir=x"])
    composed = OmegaConf.to_container(cfg, resolve=True)
    defaults = dataclasses.asdict(GenerateConfig(out_dir="x"))
    assert composed == defaults
    assert composed["sweep"] == dataclasses.asdict(SweepConfig())
    assert composed["noise"] == dataclasses.asdict(NoiseConfig())
    assert math.isinf(composed["sweep"]["snr_db"][0])
