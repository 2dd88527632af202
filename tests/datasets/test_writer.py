"""The one dataset writer: every producer (simulations, recordings, and a third one written
here) goes through datasets/writer.py, and what it writes reads back through open_dataset."""

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import brsbench.datasets.writer as writer
from brsbench.datasets import load_windows, open_dataset
from brsbench.datasets import shards as S
from brsbench.datasets.card import skeleton
from brsbench.datasets.importer import import_recordings
from brsbench.datasets.schema import (LABEL_NAMES, SCHEMA_VERSION, build_schema, extra_labels,
                                      label_row)
from brsbench.errors import DatasetExistsError
from brsbench.generator import get_bearing
from tinyset import tiny

W = 128
EXTRA = [("origin", "string")]


def _fake_produce(out_dir, seed=0, overwrite=False, fail_after=None):
    """A third producer: healthy windows of a 'target machine' (noise) beside 'simulated'
    defect windows (a tone), in two shards; it only builds rows and calls the writer."""
    rng = np.random.default_rng(seed)
    h = f"fake{seed:012d}"
    meta = {"schema_version": SCHEMA_VERSION, "generator_version": "test", "name": "fake",
            "dataset_hash": h, "channels": ["acc_yh4"], "window": W,
            "class_names": ["healthy", "0.3mm"], "class_sizes_mm": [0.0, 0.3],
            "extra_labels": [list(e) for e in EXTRA], "config": {"seed": seed}}
    schema = build_schema(["acc_yh4"], W, meta)
    loc = S.locate(str(out_dir))
    writer.check_target(loc, h, overwrite)
    bearing = get_bearing("6205")
    groups = [(0, 0.0, "real", rng.standard_normal(3 * W + 5)),
              (1, 0.3, "simulated", np.sin(np.arange(2 * W) * 0.3)),
              (2, 0.0, "real", rng.standard_normal(W))]
    files = []
    try:
        for i in range(2):
            rows = writer.Rows(["acc_yh4"], W, extra_labels(meta))
            mine = [g for g in groups if g[0] % 2 == i]
            for sim_id, d, origin, x in mine:
                rows.add(label_row(sim_id=sim_id, seed=seed, defect=d > 0, defect_mm=d,
                                   size_class=int(d > 0), speed_rpm=1797.0,
                                   speed_actual_rpm=1797.0, slip_pct=math.nan,
                                   clearance_um=math.nan, snr_db=math.nan,
                                   sample_rate_hz=12000.0, front_bearing="",
                                   rear_bearing=bearing.name, defect_bearing="rear",
                                   defective=bearing, origin=origin), [x])
            files.append(writer.ShardFile(loc, i, 2, schema, h, {"compression": "zstd"}))
            files[-1].write(rows.table(schema), len(mine))
            files[-1].close()
            if fail_after == i:
                raise KeyboardInterrupt
        writer.commit_all(loc, files)
    except BaseException:
        for f in files:
            f.discard()
        raise
    man = writer.manifest("fake", h, [f.record for f in files], None, meta["config"])
    text = skeleton(man, "fake", ["brsbench"], ["A test producer."], [], [],
                    [("acc_yh4", f"list<float32>[{W}]", "signal"), ("*", "", ""),
                     ("origin", "string", "real or simulated")], "test")
    S.write_bytes_atomic(loc, loc.path(S.CARD), text.encode())
    writer.write_manifest(loc, man)
    return groups


def test_a_third_producer_round_trips(tmp_path):
    out = tmp_path / "fake"
    groups = _fake_produce(out)
    x, labels = load_windows(str(out))
    assert x.shape == (3 + 2 + 1, 1, W) and x.dtype == np.float32
    t = labels.to_pydict()
    assert t["sim_id"] == [0, 0, 0, 2, 1, 1]  # shard 0 holds groups 0 and 2
    assert t["window_index"] == [0, 1, 2, 0, 0, 1]
    assert t["origin"] == ["real"] * 4 + ["simulated"] * 2
    assert t["fb_hz"][0] > 0 and math.isnan(t["slip_pct"][0])
    np.testing.assert_array_equal(x[:3, 0].ravel(), groups[0][3][:3 * W].astype(np.float32))
    np.testing.assert_array_equal(x[4:, 0].ravel(), groups[1][3].astype(np.float32))
    man = json.loads((out / "manifest.json").read_text())
    assert man["rows"] == 6 and man["simulations"] == 3 and man["n_shards"] == 2
    card = (out / "README.md").read_text()
    assert card.startswith("---\n") and "| `origin` | string | real or simulated |" in card
    assert "| `bpfi_hz` |" in card  # the fixed labels stand between
    open_dataset(str(out), checksum=True)


def test_the_writer_guards_a_third_producer_too(tmp_path):
    out = tmp_path / "fake"
    _fake_produce(out)
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    with pytest.raises(DatasetExistsError, match="another dataset"):
        _fake_produce(out, seed=1)
    with pytest.raises(KeyboardInterrupt):  # interrupted while staging: nothing changed
        _fake_produce(out, seed=1, overwrite=True, fail_after=1)
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    _fake_produce(out, seed=1, overwrite=True)
    assert open_dataset(str(out)).count_rows() == 6
    assert json.loads((out / "manifest.json").read_text())["dataset_hash"] == "fake000000000001"


def test_label_row_gives_every_label():
    b = get_bearing("6205")
    row = label_row(sim_id=0, seed=0, defect=False, defect_mm=0.0, size_class=0,
                    speed_rpm=1800.0, speed_actual_rpm=1800.0, slip_pct=0.0, clearance_um=1.0,
                    snr_db=math.inf, sample_rate_hz=12000.0, front_bearing="",
                    rear_bearing=b.name, defect_bearing="rear", defective=b)
    assert set(row) == set(LABEL_NAMES) - {"window_index"}
    assert row["fs_hz"] == pytest.approx(30.0)


def test_both_producers_go_through_the_one_writer(tmp_path, monkeypatch):
    """write_dataset and import_recordings write every shard through writer.ShardFile and
    build every row group with writer.Rows."""
    calls = []
    real_write, real_table = writer.ShardFile.write, writer.Rows.table

    def write(self, table, simulations):
        calls.append(("write", self.loc.root))
        return real_write(self, table, simulations)

    def table(self, schema):
        calls.append(("rows", type(self).__name__))
        return real_table(self, schema)

    monkeypatch.setattr(writer.ShardFile, "write", write)
    monkeypatch.setattr(writer.Rows, "table", table)
    tiny(tmp_path / "sim")
    sim = [c for c in calls if c[0] == "write"]
    assert {c[1] for c in sim} == {str(tmp_path / "sim")} and len(sim) >= 2
    calls.clear()
    for i in range(2):
        np.savez(tmp_path / f"r{i}.npz", acc=np.random.default_rng(i).standard_normal(4096))
    pd.DataFrame([dict(path=f"r{i}.npz", variable="acc", sample_rate_hz=12000, rpm=1750,
                       bearing="6205", condition=c, defect_mm=d)
                  for i, (c, d) in enumerate([("healthy", 0.0), ("ball", 0.3)])]
                 ).to_csv(tmp_path / "t.csv", index=False)
    import_recordings(source="files", table=str(tmp_path / "t.csv"),
                      out_dir=str(tmp_path / "real"), window=256, progress=False)
    assert ("write", str(tmp_path / "real")) in calls and ("rows", "Rows") in calls
    open_dataset(str(tmp_path / "real"), checksum=True)
    open_dataset(str(tmp_path / "sim"), checksum=True)
    assert Path(tmp_path / "real" / "README.md").read_text().startswith("---\n")
