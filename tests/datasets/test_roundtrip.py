"""Do shards round-trip: schema, labels and signals as simulated, manifest and card as written?"""

import json
import math
from pathlib import Path

import numpy as np
import pyarrow.compute as pc
import pytest

from brsbench.datasets import dataset_meta, load_windows, open_dataset, read_labels
from brsbench.datasets.schema import LABEL_NAMES, SCHEMA_VERSION
from brsbench.datasets.sweep import sim_seed
from brsbench.generator import add_noise, characteristic_frequencies, simulate


def test_layout(tiny_dir):
    root = Path(tiny_dir)
    assert sorted(p.name for p in (root / "data").iterdir()) == [
        "part-00000-of-00002.parquet", "part-00001-of-00002.parquet"]
    man = json.loads((root / "manifest.json").read_text())
    assert man["rows"] == 8 * 2 * 2 and man["simulations"] == 8 and man["n_shards"] == 2
    import hashlib
    for shard in man["shards"]:
        data = (root / shard["file"]).read_bytes()
        assert len(data) == shard["bytes"]
        assert hashlib.sha256(data).hexdigest() == shard["sha256"]


def test_schema_and_metadata(tiny_dir):
    ds = open_dataset(tiny_dir)
    assert ds.schema.names[:2] == ["acc_x4", "acc_y4"]
    assert str(ds.schema.field("acc_y4").type) == "fixed_size_list<element: float>[2048]"
    assert tuple(ds.schema.names[2:]) == LABEL_NAMES
    meta = dataset_meta(ds)
    assert meta["schema_version"] == SCHEMA_VERSION
    assert meta["class_names"] == ["healthy", "0.15mm", "0.3mm", "0.6mm"]
    assert meta["config"]["sweep"]["defect_mm"] == [0.0, 0.15, 0.3, 0.6]
    assert len(meta["dataset_hash"]) == 16 and meta["generator_version"]


def test_labels_round_trip(tiny_dir):
    t = read_labels(open_dataset(tiny_dir)).to_pydict()
    rows = list(zip(t["sim_id"], t["snr_db"], t["window_index"]))
    assert len(set(rows)) == len(rows) == 32
    for i in range(len(rows)):
        assert t["defect"][i] == (t["defect_mm"][i] > 0)
        assert t["size_class"][i] == [0.0, 0.15, 0.3, 0.6].index(t["defect_mm"][i])
        assert t["seed"][i] == sim_seed(0, t["sim_id"][i])
        f = characteristic_frequencies("7009C", t["speed_rpm"][i])
        assert t["fb_hz"][i] == pytest.approx(f["fb"]) and t["fc_hz"][i] == pytest.approx(f["fc"])
        assert t["rear_bearing"][i] == "7009C" and t["defect_bearing"][i] == "rear"
        assert t["sample_rate_hz"][i] == 25600.0 and t["speed_actual_rpm"][i] == t["speed_rpm"][i]


def test_signals_are_the_simulators_windows(tiny_dir):
    ds = open_dataset(tiny_dir)
    x, lab = load_windows(ds, filter=pc.field("sim_id") == 5)
    lab = lab.to_pydict()
    sim = simulate(speed_rpm=lab["speed_rpm"][0], defect_mm=lab["defect_mm"][0],
                   seed=lab["seed"][0], duration_s=0.16, settle_s=0.05)
    for k in range(len(lab["sim_id"])):
        w, snr = lab["window_index"][k], lab["snr_db"][k]
        want = sim.signals if math.isinf(snr) else add_noise(sim.signals, snr, lab["seed"][k])
        np.testing.assert_array_equal(x[k], want[:, w * 2048:(w + 1) * 2048])


def test_filter_on_labels_reads_no_signal(tiny_dir):
    ds = open_dataset(tiny_dir)
    t = ds.to_table(columns=["sim_id", "defect"], filter=pc.field("defect_mm") == 0.3)
    assert t.num_rows == 8 and set(t.column("defect").to_pylist()) == {True}
    assert "acc_x4" not in t.column_names


def test_card(tiny_dir):
    card = (Path(tiny_dir) / "README.md").read_text()
    assert card.startswith("---\nconfigs:")
    assert "data/*.parquet" in card
    assert "| 0 (healthy) | 2 | 8 |" in card  # 2 simulations, 8 windows per size
    assert "| 4000 | 1 | inf | 4 | 8 |" in card
    assert "brsbench.datasets.write_dataset(...)  # from Python" in card  # made by tiny()


def test_other_readers(tiny_dir):
    polars = pytest.importorskip("polars")
    df = polars.read_parquet(f"{tiny_dir}/data/*.parquet")
    assert df.height == 32 and df["acc_y4"].dtype == polars.Array(polars.Float32, 2048)
    duckdb = pytest.importorskip("duckdb")
    con = duckdb.connect()
    n = con.execute(f"select count(*) from '{tiny_dir}/data/*.parquet' where defect").fetchall()[0][0]
    assert n == 24


def test_hugging_face_parquet_loader(tiny_dir, tmp_path, monkeypatch):
    hf = pytest.importorskip("datasets")
    monkeypatch.setenv("HF_DATASETS_OFFLINE", "1")
    monkeypatch.setenv("HF_HUB_OFFLINE", "1")
    d = hf.load_dataset("parquet", data_files=f"{tiny_dir}/data/*.parquet", split="train",
                        cache_dir=str(tmp_path / "hf"))
    assert d.num_rows == 32
    assert len(d[0]["acc_y4"]) == 2048 and "sim_id" in d.column_names
