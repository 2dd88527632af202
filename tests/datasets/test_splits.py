"""Do the splits hold whole simulations on one side only, and shift what they say they shift?"""

import numpy as np
import pytest

from brsbench.datasets import open_dataset, read_labels
from brsbench.datasets.splits import SPLITS, make_split


def _labels(n_speeds=6, sizes=(0.0, 0.1, 0.15, 0.3, 0.6), clearances=(0.5, 1.0, 2.0, 4.0),
            snrs=(np.inf, 10.0, 4.0, 0.0, -4.0), windows=3):
    rows = {k: [] for k in ("sim_id", "defect_mm", "speed_rpm", "clearance_um", "snr_db")}
    sim = 0
    for sp in range(n_speeds):
        for d in sizes:
            for c in clearances:
                for snr in snrs:
                    for _ in range(windows):
                        rows["sim_id"].append(sim)
                        rows["defect_mm"].append(d)
                        rows["speed_rpm"].append(2000.0 + 1000 * sp)
                        rows["clearance_um"].append(c)
                        rows["snr_db"].append(snr)
                sim += 1
    return {k: np.asarray(v) for k, v in rows.items()}


@pytest.mark.parametrize("name", SPLITS)
@pytest.mark.parametrize("seed", [0, 1])
def test_no_simulation_crosses_parts(name, seed):
    lab = _labels()
    sp = make_split(lab, name, seed)
    sims = {p: set(lab["sim_id"][sp.part(p)]) for p in ("train", "val", "test")}
    # sim2real tests on another (real) dataset: its own test part is empty, by design
    assert sims["train"] and sims["val"] and (bool(sims["test"]) == (name != "sim2real"))
    assert not sims["train"] & sims["val"]
    assert not sims["train"] & sims["test"]
    assert not sims["val"] & sims["test"]
    rows = np.concatenate([sp.train, sp.val, sp.test])
    assert len(rows) == len(set(rows))


def test_iid_is_stratified_and_covers_every_row():
    lab = _labels()
    sp = make_split(lab, "iid", 0)
    assert len(sp.train) + len(sp.val) + len(sp.test) == len(lab["sim_id"])
    for part in (sp.train, sp.val, sp.test):
        assert set(lab["defect_mm"][part]) == {0.0, 0.1, 0.15, 0.3, 0.6}


@pytest.mark.parametrize("name, key", [("speed_shift", "speed_rpm"),
                                       ("clearance_shift", "clearance_um")])
def test_shifted_values_are_unseen_in_training(name, key):
    lab = _labels()
    sp = make_split(lab, name, 0)
    test_values = set(lab[key][sp.test])
    assert test_values and not test_values & set(lab[key][sp.train])
    assert not test_values & set(lab[key][sp.val])
    assert min(test_values) > max(lab[key][sp.train])


def test_noise_shift_trains_high_and_tests_low():
    lab = _labels()
    sp = make_split(lab, "noise_shift", 0)
    assert lab["snr_db"][sp.train].min() >= 10 and lab["snr_db"][sp.val].min() >= 10
    assert lab["snr_db"][sp.test].max() <= 0


def test_size_shift_tests_smaller_unseen_defects():
    lab = _labels()
    sp = make_split(lab, "size_shift", 0)
    train_sizes = set(lab["defect_mm"][sp.train]) - {0.0}
    test_sizes = set(lab["defect_mm"][sp.test]) - {0.0}
    assert test_sizes and not test_sizes & train_sizes
    assert max(test_sizes) < min(train_sizes)
    assert 0.0 in set(lab["defect_mm"][sp.test]) and 0.0 in set(lab["defect_mm"][sp.train])


def test_on_a_real_dataset(tiny_dir):
    lab = read_labels(open_dataset(tiny_dir)).to_pydict()
    for name in ("iid", "speed_shift", "noise_shift", "size_shift"):
        sp = make_split(lab, name, 0)
        sims = [set(np.asarray(lab["sim_id"])[sp.part(p)]) for p in ("train", "val", "test")]
        assert all(sims), name  # even 8 simulations fill every part
        assert not (sims[0] & sims[1] or sims[0] & sims[2] or sims[1] & sims[2])
    with pytest.raises(ValueError, match="clearance_um"):
        make_split(lab, "clearance_shift", 0)  # tiny has one clearance
    with pytest.raises(ValueError, match="split must be one of"):
        make_split(lab, "random", 0)


def test_sim2real_trains_and_validates_on_every_simulation_stratified():
    lab = _labels()
    sp = make_split(lab, "sim2real", 0, fractions=(0.8, 0.2, 0.0))
    assert len(sp.test) == 0 and len(sp.train) + len(sp.val) == len(lab["sim_id"])
    for part in (sp.train, sp.val):
        assert set(lab["defect_mm"][part]) == {0.0, 0.1, 0.15, 0.3, 0.6}
    assert len(set(lab["sim_id"][sp.val])) == pytest.approx(0.2 * 120, abs=1)


def _rig_labels(n=400, seed=3):
    """``n`` simulations of one window each, five sizes, three randomised rig keys and one
    defect key (which is not the rig)."""
    rng = np.random.default_rng(seed)
    rig = [{"key": "sensor.freq_hz[0]", "column": "sensor_freq_hz_0", "low": 500.0,
            "high": 6000.0},
           {"key": "sensor.gain[0]", "column": "sensor_gain_0", "low": 0.2, "high": 1.5},
           {"key": "measurement.background_rms", "column": "measurement_background_rms",
            "low": 0.2, "high": 1.0},
           {"key": "defect_model.contact_share", "column": "defect_model_contact_share",
            "low": 0.05, "high": 0.6}]
    lab = {"sim_id": np.arange(n), "defect_mm": np.tile([0.0, 0.1, 0.2, 0.3, 0.4], n // 5),
           "speed_rpm": np.full(n, 1750.0), "clearance_um": np.full(n, 5.0),
           "snr_db": np.full(n, np.inf)}
    for r in rig:
        lab[r["column"]] = r["low"] + rng.random(n) * (r["high"] - r["low"])
    return lab, rig


def test_rig_shift_validates_on_a_cap_of_the_rig_space_no_training_rig_reaches():
    from brsbench.datasets.splits import rig_shift_region, rig_space

    lab, randomized = _rig_labels()
    rig = rig_space(randomized)
    assert [r["key"] for r in rig] == [r["key"] for r in randomized[:3]]  # not the defect's
    sp = make_split(lab, "sim2real", 7, fractions=(0.8, 0.2, 0.0), validation="rig_shift",
                    rig=rig)
    assert len(sp.test) == 0 and len(sp.train) + len(sp.val) == 400
    assert len(sp.val) == pytest.approx(80, abs=1)
    # the reach of every validation rig toward the corner exceeds every training rig's
    region, where = rig_shift_region(lab, np.arange(400), rig, 7, 0.2)
    assert set(sp.val) == set(np.flatnonzero(region)) and "corner" in where
    u = np.stack([(lab[r["column"]] - r["low"]) / (r["high"] - r["low"]) for r in rig], 1)
    reach_by_sign = {}
    for signs in np.array(np.meshgrid(*[[-1, 1]] * 3)).T.reshape(-1, 3):
        s = (u - 0.5) @ signs / 3
        reach_by_sign[tuple(signs)] = s[sp.val].min() > s[sp.train].max()
    assert sum(reach_by_sign.values()) == 1  # exactly one corner separates them: the drawn one
    # every class is in both parts (the rig keys are drawn apart from the defect)
    for part in (sp.train, sp.val):
        assert set(lab["defect_mm"][part]) == {0.0, 0.1, 0.2, 0.3, 0.4}
    # the split's seed fixes the corner: the same rigs for every model and seed
    again = make_split(lab, "sim2real", 7, fractions=(0.8, 0.2, 0.0), validation="rig_shift",
                       rig=rig)
    assert np.array_equal(again.val, sp.val)
    other = [make_split(lab, "sim2real", s, fractions=(0.8, 0.2, 0.0),
                        validation="rig_shift", rig=rig).val for s in range(8)]
    assert len({tuple(v) for v in other}) > 1
    # the held-out region is said in the record
    assert "sensor.freq_hz[0]" in sp.held_out and "defect_model" not in sp.held_out


def test_rig_shift_refuses_what_it_cannot_do():
    lab, randomized = _rig_labels()
    with pytest.raises(ValueError, match="randomises no rig key.*split.validation=random"):
        make_split(lab, "sim2real", 0, validation="rig_shift", rig=[])
    with pytest.raises(ValueError, match="sim2real only"):
        make_split(lab, "iid", 0, validation="rig_shift", rig=randomized)
    with pytest.raises(ValueError, match="split.validation='held'.*rig_shift"):
        make_split(lab, "sim2real", 0, validation="held", rig=randomized)


def test_rig_shift_keeps_every_class_in_both_parts_of_a_small_dataset():
    """Ten simulations whose five furthest rigs are all healthy: one cut would validate on
    healthy rigs alone, so each class's own cap is taken instead, and the record says so."""
    from brsbench.datasets.splits import rig_shift_region

    lab, randomized = _rig_labels(n=10)
    rig = randomized[:1]
    far, _ = rig_shift_region(lab, np.arange(10), rig, 0, 0.5)  # one cut, no classes
    lab["defect_mm"] = np.where(far, 0.0, 0.3)
    sp = make_split(lab, "sim2real", 0, fractions=(0.8, 0.2, 0.0), validation="rig_shift",
                    rig=rig)
    assert set(lab["defect_mm"][sp.val]) == {0.0, 0.3} == set(lab["defect_mm"][sp.train])
    assert "per class" in sp.held_out
    # each class's validation rigs are its own furthest
    reach = lab[rig[0]["column"]] * (1 if lab[rig[0]["column"]][far].min() >
                                     lab[rig[0]["column"]][~far].max() else -1)
    for d in (0.0, 0.3):
        mine = lab["defect_mm"] == d
        assert reach[mine & np.isin(np.arange(10), sp.val)].min() > \
            reach[mine & np.isin(np.arange(10), sp.train)].max()


def test_rig_shift_refuses_rigs_that_do_not_vary_or_are_not_labelled():
    lab, randomized = _rig_labels()
    rig = randomized[:3]
    flat = dict(lab, **{r["column"]: np.full(400, r["low"]) for r in rig})
    with pytest.raises(ValueError, match="same rig.*split.validation=random"):
        make_split(flat, "sim2real", 0, validation="rig_shift", rig=rig)
    gone = {k: v for k, v in lab.items() if k != rig[1]["column"]}
    with pytest.raises(ValueError, match="sensor.gain\\[0\\].*'sensor_gain_0'"):
        make_split(gone, "sim2real", 0, validation="rig_shift", rig=rig)
    nan = dict(lab, **{rig[0]["column"]: np.r_[np.nan, lab[rig[0]["column"]][1:]]})
    with pytest.raises(ValueError, match="not finite"):
        make_split(nan, "sim2real", 0, validation="rig_shift", rig=rig)


def test_rig_shift_places_a_log_drawn_key_in_its_log_range():
    """A key drawn log-uniformly (``scale: log`` in the metadata) is placed by its logarithm:
    the range's geometric centre is its middle, as the draw made it; a damaged entry (a range
    or value <= 0) is refused by its key."""
    from brsbench.datasets.splits import _rig_coordinates

    rig = [dict(key="sensor.zeta[0]", column="z", low=0.005, high=0.1, scale="log"),
           dict(key="measurement.gain_db", column="g", low=-3.0, high=3.0)]
    lab = {"z": np.array([0.005, np.sqrt(0.005 * 0.1), 0.1]), "g": np.array([-3.0, 0.0, 3.0])}
    u = _rig_coordinates(lab, np.arange(3), rig)
    assert np.allclose(u, [[0.0, 0.0], [0.5, 0.5], [1.0, 1.0]])
    lab["z"][0] = -0.01
    with pytest.raises(ValueError, match=r"sensor.zeta\[0\] is drawn log-uniformly.*<= 0"):
        _rig_coordinates(lab, np.arange(3), rig)


@pytest.mark.parametrize("randomized, where", [
    ({"key": "a"}, "randomized = "),
    ([["sensor.zeta[0]", 0.0, 1.0]], r"randomized\[0\] = "),
    ([{"key": 3, "column": "c", "low": 0.0, "high": 1.0}], r"randomized\[0\]\.key = 3"),
    ([{"key": "sensor.zeta[0]", "column": "c", "low": "0.01", "high": 0.1}],
     r"randomized\[0\]\.low = '0\.01' is not a finite number"),
    ([{"key": "sensor.zeta[0]", "column": "c", "low": 0.01, "high": float("nan")}],
     r"randomized\[0\]\.high = nan"),
    ([{"key": "sensor.zeta[0]", "column": "c", "low": 0.01, "high": 0.1, "scale": "ln"}],
     r"randomized\[0\]\.scale = 'ln' is not linear or log"),
    ([{"key": "sensor.zeta[0]", "column": "c", "low": 0.01, "high": 0.1, "group": 5}],
     r"randomized\[0\]\.group = 5"),
])
def test_hostile_randomized_metadata_is_refused_by_its_index(randomized, where):
    """A dataset's metadata is read from a file someone else may have made: an entry the rig
    space cannot use is refused naming it, never a TypeError deep in the split."""
    from brsbench.datasets.splits import rig_space
    from brsbench.errors import UserError

    with pytest.raises(UserError, match=where + r".*regenerate it, or pass "
                       r"split\.validation=random"):
        rig_space(randomized)
    good = [{"key": "sensor.zeta[0]", "column": "sensor_zeta_0", "low": 0.01, "high": 0.1,
             "scale": "log", "group": "damping"},
            {"key": "defect_model.jitter_pct", "column": "j", "low": 0.5, "high": 2}]
    assert rig_space(good) == good[:1] and rig_space(None) == []
