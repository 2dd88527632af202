"""Defect locations as a sweep axis: crossed with the grid, a healthy point simulated once, the
case told where its defect is, a ``defect_location`` column only where the sweep places
defects beyond the ball, and one rule for datasets without it (every dataset made before)."""

import json
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
from tinyset import LOCATED, TINY, tiny

from brsbench.datasets import build_points, dataset_meta, open_dataset, read_labels, write_dataset
from brsbench.datasets.schema import LOCATIONS, defect_locations
from brsbench.datasets.stats import load_summary
from brsbench.datasets.write import dataset_hash, to_generate_config

GOLDEN = Path(__file__).parents[1] / "golden" / "tiny_stats.json"


def _points(**sweep):
    return build_points(to_generate_config(out_dir="unused", sweep=sweep))


def test_locations_are_crossed_with_the_grid_and_a_healthy_point_is_simulated_once():
    pts = _points(speed_rpm=[4000, 6000], defect_mm=[0, 0.3, 0.6], clearance_um=[1, 2],
                  defect_location=["ball", "inner", "outer"], replicates=2)
    # per speed and clearance: healthy once, each of 2 sizes at each of 3 locations; x 2 reps
    assert len(pts) == 2 * 2 * (1 + 2 * 3) * 2
    assert [p.sim_id for p in pts] == list(range(len(pts)))
    assert len({p.seed for p in pts}) == len(pts)
    healthy = [p for p in pts if p.defect_mm == 0]
    assert len(healthy) == 2 * 2 * 2 and {p.defect_location for p in healthy} == {"none"}
    cells = {}
    for p in pts:
        if p.defect_mm > 0:
            key = (p.speed_rpm, p.defect_mm, p.clearance_um, p.defect_location)
            cells[key] = cells.get(key, 0) + 1
    assert len(cells) == 2 * 2 * 2 * 3 and set(cells.values()) == {2}
    # a healthy point's case carries no location; a defective one's carries its own
    assert healthy[0].case() == {}
    assert {p.case()["defect_location"] for p in pts if p.defect_mm > 0} == {
        "ball", "inner", "outer"}


def test_the_ball_alone_enumerates_the_points_as_before_the_axis():
    grid = dict(speed_rpm=[4000, 6000], defect_mm=[0, 0.15, 0.3], clearance_um=[1, 2])
    pts = _points(**grid)
    assert pts == _points(**grid, defect_location=["ball"])
    # the product of the axes in their order, as it was enumerated before
    want = [(s, d, c) for s in grid["speed_rpm"] for d in grid["defect_mm"]
            for c in grid["clearance_um"]]
    assert [(p.speed_rpm, p.defect_mm, p.clearance_um) for p in pts] == want
    assert [p.defect_location for p in pts] == ["none" if d == 0 else "ball"
                                                for _, d, _ in want]


def test_drawn_sizes_are_crossed_with_the_locations():
    pts = _points(speed_rpm=[4000], defect_mm=[0.1, 0.5], drawn=["defect_mm"], n_draws=5,
                  defect_location=["inner", "outer"])
    assert len(pts) == 5 * 2
    assert [p.defect_location for p in pts] == ["inner", "outer"] * 5
    assert len({p.defect_mm for p in pts}) == 5


@pytest.mark.parametrize("value, words", [
    ([], ["sweep.defect_location is empty", "[]", "sweep.defect_location=[ball,inner,outer]"]),
    (["ball", "inner", "ball"], ["sweep.defect_location repeats", "'inner', 'ball'",
                                 "sweep.defect_location=[ball,inner,outer]"]),
    (["ball", "cage"], ["sweep.defect_location[1]", "'cage'", "'ball', 'inner', 'outer'",
                        "docs/model.md section 14"]),
    ("inner", ["sweep.defect_location", "a list", "'inner'"]),
])
def test_a_bad_location_axis_is_refused_before_any_simulation(value, words, monkeypatch,
                                                              tmp_path):
    import brsbench.datasets.write as W

    def boom(*a, **k):
        raise AssertionError("simulated before validating")

    monkeypatch.setattr(W, "simulate_batch", boom)
    with pytest.raises(ValueError) as info:
        write_dataset(out_dir=str(tmp_path / "ds"), sweep={"defect_location": value},
                      progress=False)
    for w in words:
        assert w in str(info.value), str(info.value)
    assert not (tmp_path / "ds").exists()


def test_each_simulation_is_told_where_its_defect_is(monkeypatch, tmp_path):
    import brsbench.datasets.write as W

    cases = []
    real = W.simulate_batch

    def spy(batch, **kw):
        cases.extend(batch)
        return real(batch, **kw)

    monkeypatch.setattr(W, "simulate_batch", spy)
    write_dataset(out_dir=str(tmp_path / "ds"), duration_s=0.1, settle_s=0.02, window=1024,
                  progress=False, stats=False, shard={"count": 1},
                  sweep={"speed_rpm": [4000.0], "defect_mm": [0.0, 0.3],
                         "defect_location": ["ball", "inner"]})
    assert [(c["defect_mm"], c.get("defect_location")) for c in cases] == [
        (0.0, None), (0.3, "ball"), (0.3, "inner")]


def test_a_dataset_of_the_ball_alone_has_no_location_column_and_keeps_its_bytes(tiny_dir,
                                                                                tmp_path):
    ds = open_dataset(tiny_dir)
    assert "defect_location" not in ds.schema.names
    assert "defect_location" not in dataset_meta(ds)["config"]["sweep"]
    # the axis at its default, given explicitly: the same dataset, byte for byte
    again = tiny(tmp_path / "ball", sweep={**TINY["sweep"], "defect_location": ["ball"]})
    assert again.dataset_hash == dataset_meta(ds)["dataset_hash"]
    assert again.dataset_hash == load_summary(str(GOLDEN))["dataset"]["dataset_hash"]
    a = json.loads((Path(tiny_dir) / "manifest.json").read_text())["shards"]
    b = json.loads((tmp_path / "ball" / "manifest.json").read_text())["shards"]
    assert [s["sha256"] for s in a] == [s["sha256"] for s in b]


#: the content hashes of the shipped presets, before the location axis existed: the axis's
#: default stays out of every dataset's content (tests/golden/tiny_stats.json holds tiny's).
#: The cwru presets moved on purpose (section 14's defects); cwru_edge, the cwru preset as it
#: was, gives the old cwru and cwru_small hashes under their names
PRESET_HASHES = {"tiny": "3b5e5b0f238847f0", "small": "25442a3e12fbfaa7",
                 "benchmark": "d2018232567d7ce9", "paper": "5e18fdae632e5377"}
OLD_CWRU = {"cwru": ("dc85f92fafcd111a", []),
            "cwru_small": ("6c70f73fac8304d3", ["sweep.n_draws=5", "shard.count=2"])}


@pytest.mark.parametrize("preset", sorted(PRESET_HASHES))
def test_the_presets_keep_their_hashes(preset):
    from hydra import compose, initialize_config_module
    from omegaconf import OmegaConf

    from brsbench.config import register_configs

    register_configs()
    with initialize_config_module(config_module="brsbench.conf", version_base="1.3"):
        cfg = compose(config_name="generate", overrides=[f"dataset={preset}", "out_dir=x"])
    cfg = to_generate_config(OmegaConf.to_container(cfg, resolve=True))
    assert dataset_hash(cfg) == PRESET_HASHES[preset]
    located = to_generate_config(cfg, sweep={"defect_location": ["ball", "outer"]})
    assert dataset_hash(located) != PRESET_HASHES[preset]


def test_a_dataset_sweeping_locations_labels_every_row(located_dir):
    ds = open_dataset(located_dir)
    assert ds.schema.field("defect_location").type == pa.string()
    meta = dataset_meta(ds)
    assert ["defect_location", "string"] in meta["extra_labels"]
    assert meta["class_names"] == ["healthy", "0.15mm", "0.3mm", "0.6mm"]  # ball sizes
    t = read_labels(ds).to_pandas()
    pts = build_points(to_generate_config(out_dir="x", **LOCATED))
    want = {p.sim_id: p.defect_location for p in pts}
    assert (t.defect_location == t.sim_id.map(want)).all()
    assert set(t.defect_location) == {"none", "ball", "inner", "outer"}
    assert (t.defect == (t.defect_location != "none")).all()
    # the size task's classes are the ball's: a race defect has no size class
    race = t.defect_location.isin(["inner", "outer"])
    assert (t.size_class[race] == -1).all() and (t.size_class[~race] >= 0).all()
    card = (Path(located_dir) / "README.md").read_text()
    assert "| 0.3 | inner | 4 | 16 |" in card and "| 0 (healthy) | none | 4 | 16 |" in card
    stats = json.loads((Path(located_dir) / "stats.json").read_text())
    assert stats["group_by"] == ["speed_rpm", "defect_mm", "defect_location", "clearance_um",
                                 "snr_db"]
    assert {g["condition"]["defect_location"] for g in stats["groups"]} == set(LOCATIONS)


def test_a_missing_location_column_reads_as_the_ball_where_there_is_a_defect():
    defect = np.array([False, True, True])
    assert defect_locations({"defect": defect}).tolist() == ["none", "ball", "ball"]
    # an imported dataset's condition
    cond = np.array(["healthy", "ball", "inner_race", "outer_race"], dtype=object)
    assert defect_locations({"defect": cond != "healthy", "condition": cond}).tolist() == [
        "none", "ball", "inner", "outer"]
    # the column, where there is one, says it
    col = np.array(["none", "outer", "ball"], dtype=object)
    assert defect_locations({"defect": defect, "defect_location": col}).tolist() == [
        "none", "outer", "ball"]
    with pytest.raises(ValueError, match="condition 'cage_race'.*brsbench-import"):
        defect_locations({"defect": np.array([True]),
                          "condition": np.array(["cage_race"], dtype=object)})


def test_splits_stratify_by_size_and_location_where_the_column_is():
    from collections import Counter

    from brsbench.datasets.splits import make_split

    # 10 simulations of each (size, location), one row each
    cells = [(0.0, "none")] + [(d, w) for d in (0.15, 0.3, 0.6) for w in ("ball", "inner",
                                                                          "outer")]
    rows = [c for c in cells for _ in range(10)]
    t = {"sim_id": np.arange(len(rows)), "defect_mm": np.array([d for d, _ in rows]),
         "defect_location": np.array([w for _, w in rows], dtype=object),
         "speed_rpm": np.full(len(rows), 4000.0), "clearance_um": np.ones(len(rows)),
         "snr_db": np.full(len(rows), np.inf)}
    sp = make_split(t, "iid", 0)
    for part, n in ((sp.train, 6), (sp.val, 2), (sp.test, 2)):
        assert Counter(rows[i] for i in part) == {c: n for c in cells}
    # without the column (a dataset of the ball alone) the split stratifies by size alone,
    # and the locations of one size fall as they may
    plain = {k: v for k, v in t.items() if k != "defect_location"}
    by_size = make_split(plain, "iid", 0)
    assert Counter(rows[i] for i in by_size.test) != {c: 2 for c in cells}


@pytest.mark.parametrize("name", sorted(OLD_CWRU))
def test_the_previous_cwru_presets_are_reproducible(name):
    """The boards published with the cwru presets before section 14 name their dataset's hash;
    cwru_edge regenerates exactly that content."""
    from hydra import compose, initialize_config_module
    from omegaconf import OmegaConf

    from brsbench.config import register_configs

    want, extra = OLD_CWRU[name]
    register_configs()
    with initialize_config_module(config_module="brsbench.conf", version_base="1.3"):
        old = compose(config_name="generate",
                      overrides=["dataset=cwru_edge", f"name={name}", "out_dir=x", *extra])
        new = compose(config_name="generate", overrides=[f"dataset={name}", "out_dir=x"])
    assert dataset_hash(to_generate_config(OmegaConf.to_container(old, resolve=True))) == want
    assert dataset_hash(to_generate_config(OmegaConf.to_container(new, resolve=True))) != want
