"""A dataset on the target's healthy history (``background_dir``): every row a real healthy
window, a defective one plus the scaled contribution of the defect (the defective run minus
the same seed's healthy run); the manifest's record of the history; the refusals."""

import dataclasses
import json

import numpy as np
import pytest

from brsbench.datasets import write_dataset
from brsbench.datasets.history import history_split
from brsbench.datasets.read import content_hash
from brsbench.datasets.read import load_windows, open_verified
from brsbench.datasets.sweep import build_points, randomized_case
from brsbench.datasets.write import simulate_kwargs, to_generate_config, validate
from brsbench.errors import UserError
from brsbench.generator.simulate import simulate
from tinyset import real_recordings

W = 2048
#: a small rig on the real set's terms: 12 kHz, acc_y4, 2048-sample windows, 2 per simulation
RIG = dict(name="hist", duration_s=0.35, settle_s=0.05, sample_rate_hz=12000.0, window=W,
           channels=["acc_y4"], progress=False, rotor=dict(front_bearing="6205",
                                                            rear_bearing="6205"),
           sweep=dict(speed_rpm=[1800.0], defect_mm=[0.0, 0.3], clearance_um=[1.0],
                      replicates=3),
           measurement=dict(background_rms=0.5, gain_db=2.0, rolloff_hz=4000.0),
           randomize=[{"key": "measurement.gain_db", "low": -3.0, "high": 3.0}],
           background_severity=[0.5, 2.0], shard={"count": 1})


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("hist")
    real = real_recordings(tmp, [("healthy", 1.0), ("ball", 1.0)])
    out = tmp / "hist"
    write_dataset(out_dir=str(out), background_dir=real, **RIG)
    x, table = load_windows(str(out))
    labels = {k: np.asarray(v) for k, v in table.to_pydict().items()}
    xr, tr = load_windows(real)
    lr = {k: np.asarray(v) for k, v in tr.to_pydict().items()}
    return dict(real=real, out=str(out), x=x, labels=labels, xr=xr, lr=lr)


def _real_window(made, rec, win):
    lr = made["lr"]
    row = np.flatnonzero((lr["recording"] == rec) & (lr["window_index"] == win))
    assert len(row) == 1
    return made["xr"][row[0]]


def test_a_defective_row_is_its_background_plus_the_scaled_difference_of_two_runs(made):
    cfg = to_generate_config(out_dir=made["out"], background_dir=made["real"], **RIG)
    point = next(p for p in build_points(cfg) if p.defect_mm > 0)
    lab = made["labels"]
    rows = np.flatnonzero(lab["sim_id"] == point.sim_id)
    case = dict(speed_rpm=point.speed_actual_rpm, clearance_um=point.clearance_um,
                seed=point.seed, slip_pct=point.slip_pct)
    common = simulate_kwargs(cfg)
    common["measurement"] = {**dataclasses.asdict(common["measurement"]),
                             **randomized_case(cfg, point).get("measurement", {})}
    a = simulate(defect_mm=point.defect_mm, defect_location="ball", **case, **common).signals
    b = simulate(defect_mm=0.0, **case, **common).signals
    assert common["measurement"]["background_rms"] == 0.0  # the chain's noise is not doubled
    diff = a.astype(np.float64) - b.astype(np.float64)
    assert np.abs(diff).max() > 0
    for k, r in enumerate(rows):
        assert lab["window_index"][r] == k
        s = lab["background_severity"][r]
        assert 0.5 <= s <= 2.0
        bg = _real_window(made, lab["background_recording"][r], lab["background_window"][r])
        expected = bg.astype(np.float64) + s * diff[:, k * W:(k + 1) * W]
        np.testing.assert_allclose(made["x"][r], expected, rtol=0, atol=1e-5)


def test_healthy_rows_are_exactly_real_history_windows(made):
    lab = made["labels"]
    healthy = np.flatnonzero(~lab["defect"])
    assert len(healthy) == 6
    for r in healthy:
        assert lab["background_severity"][r] == 0.0
        assert lab["background_window"][r] in range(4)  # the first half of 8 windows
        bg = _real_window(made, lab["background_recording"][r], lab["background_window"][r])
        assert np.array_equal(made["x"][r], bg)
    # and every row of the dataset stands on a history window, never a later one
    assert set(lab["background_window"]) <= {0, 1, 2, 3}
    assert set(lab["background_recording"]) == {0}


def test_the_manifest_records_the_history(made):
    man = json.load(open(f"{made['out']}/manifest.json"))
    _, man_r = open_verified(made["real"])
    bg = man["background"]
    assert bg["path"] == made["real"] and bg["content_hash"] == content_hash(man_r)
    assert bg["fraction"] == 0.5
    [rec] = bg["recordings"]
    assert rec["recording"] == 0 and rec["windows"] == 8
    assert rec["history_windows"] == [0, 1, 2, 3]
    assert rec["sha256"] == man_r["sources"][0]["sha256"]
    assert man["config"]["background_dir"] == made["real"]


def test_history_split_takes_the_first_share_of_each_healthy_recording():
    rec = np.array([0] * 5 + [1] * 4 + [2] * 4)
    win = np.concatenate([np.arange(5), np.arange(4), np.arange(4)])
    healthy = np.array([True] * 9 + [False] * 4)
    got = history_split(rec, win, healthy, 0.5)
    assert list(np.flatnonzero(got)) == [0, 1, 5, 6]  # floor(2.5), floor(2); none of a fault


@pytest.fixture(scope="module")
def real(tmp_path_factory):
    return real_recordings(tmp_path_factory.mktemp("bg"), [("healthy", 1.0), ("ball", 1.0)])


@pytest.mark.parametrize("override, words", [
    ({"sample_rate_hz": 10000.0}, ["sample_rate_hz=10000", "12000 Hz", "brsbench-import"]),
    ({"window": 1024}, ["window=1024", "2048 samples", "window=2048"]),
    ({"channels": ["acc_x4"]}, ["channels=['acc_x4']", "['acc_y4']", "channel=acc_x4"]),
    ({"background_fraction": 0.1}, ["background_fraction", "0.1", "at least 0.125"]),
    ({"sweep": dict(RIG["sweep"], snr_db=[float("inf"), 0.0])}, ["sweep.snr_db", "[inf]"]),
    ({"randomize": [{"key": "measurement.background_rms", "low": 0.1, "high": 1.0}]},
     ["randomize", "measurement.background_rms", "remove the entry"]),
    ({"background_severity": [2.0, 1.0]}, ["background_severity", "low <= high"]),
])
def test_refusals_name_the_key_the_value_and_the_fix(real, tmp_path, override, words):
    with pytest.raises(UserError) as err:
        validate(out_dir=str(tmp_path / "o"), background_dir=real, **{**RIG, **override})
    for w in words:
        assert w in str(err.value), (w, str(err.value))


def test_a_missing_or_synthetic_background_is_refused(tmp_path, tiny_dir):
    with pytest.raises(UserError, match="background_dir=.*no such folder.*brsbench-import"):
        validate(out_dir=str(tmp_path / "o"), background_dir=str(tmp_path / "none"), **RIG)
    with pytest.raises(UserError, match="background_dir must be a real dataset"):
        validate(out_dir=str(tmp_path / "o"), background_dir=tiny_dir, **RIG)


def _compose(overrides):
    from hydra import compose, initialize_config_module
    from omegaconf import OmegaConf

    from brsbench.config import register_configs

    register_configs()
    with initialize_config_module(config_module="brsbench.conf", version_base="1.3"):
        return OmegaConf.to_container(compose(config_name="generate", overrides=[
            "out_dir=unused", *overrides]), resolve=True)


def test_the_cwru_history_preset_validates_on_a_cwru_like_import(tmp_path):
    import pandas as pd

    from brsbench.datasets.importer import import_recordings

    x = np.random.default_rng(3).standard_normal(6 * W)
    np.savez(tmp_path / "h.npz", acc=x)
    pd.DataFrame([dict(path="h.npz", variable="acc", sample_rate_hz=12000.0, rpm=1797,
                       bearing="6205", condition="healthy", defect_mm=0.0)]).to_csv(
        tmp_path / "t.csv", index=False)
    real = str(tmp_path / "real")
    import_recordings(source="files", src_dir=str(tmp_path), table=str(tmp_path / "t.csv"),
                      out_dir=real, channel="acc_yh4", progress=False)
    cfg, points, _ = validate(_compose(["dataset=cwru_history", f"background_dir={real}"]))
    assert cfg.name == "cwru_history" and cfg.background_dir == real
    assert {p.defect_location for p in points} == {"none", "ball", "inner", "outer"}
    assert not [r.key for r in cfg.randomize if r.key.startswith("measurement.")
                and r.key not in ("measurement.gain_db", "measurement.rolloff_hz")]
    # the cwru preset itself draws the chain's additive levels: refused, with the fix
    with pytest.raises(UserError, match="randomize.*remove the entry"):
        validate(_compose(["dataset=cwru", f"background_dir={real}"]))
