"""What is read is what was written: every shard's size and sha256 are checked against the
manifest when a dataset is opened, by every reader (open_dataset, load_windows, the bench's
loader, brsbench-predict), once per shard file and process; a damaged manifest is named."""

import json
import shutil

import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest

from brsbench.datasets import load_windows, open_dataset
from brsbench.datasets import read as R
from brsbench.datasets import shards as S
from brsbench.errors import CorruptShardError


@pytest.fixture
def hashed(monkeypatch):
    """The files the readers hash (each ``shards.sha256_of`` call), in order."""
    calls = []
    real = S.sha256_of
    monkeypatch.setattr(S, "sha256_of", lambda loc, p, *a: calls.append(p) or real(loc, p, *a))
    return calls


def _copy(tiny_dir, tmp_path):
    out = tmp_path / "ds"
    shutil.copytree(tiny_dir, out)
    return out


def _swap_in_other_labels(ds):
    """Replace shard 0 by a valid shard of other labels (every defect_mm doubled), and make the
    manifest's and the record's byte counts agree with it: only the sha256 can tell."""
    man = json.loads((ds / "manifest.json").read_text())
    entry = man["shards"][0]
    path = ds / entry["file"]
    t = pq.read_table(path)
    i = t.schema.get_field_index("defect_mm")
    t = t.set_column(i, t.schema.field(i), pc.multiply(t.column(i), 2.0))
    pq.write_table(t, path, compression="zstd", write_page_checksum=True)
    entry["bytes"] = path.stat().st_size
    (ds / "manifest.json").write_text(json.dumps(man))
    return entry["file"]


def test_a_shard_replaced_by_another_valid_shard_is_refused_by_every_reader(tiny_dir, tmp_path):
    from brsbench.models import benchmark

    ds = _copy(tiny_dir, tmp_path)
    open_dataset(str(ds))  # verifies as written
    name = _swap_in_other_labels(ds)
    for read in (open_dataset, load_windows, benchmark.load):
        with pytest.raises(CorruptShardError, match=f"{name}.*sha256"):
            read(str(ds))
    assert open_dataset(str(ds), checksum=False) is not None  # the opt-out says it skips it


def test_the_sha256_is_computed_once_per_file_and_again_when_the_file_changes(
        tiny_dir, tmp_path, hashed):
    ds = _copy(tiny_dir, tmp_path)
    calls = hashed
    n = len(json.loads((ds / "manifest.json").read_text())["shards"])
    open_dataset(str(ds))
    open_dataset(str(ds))
    load_windows(str(ds))
    assert len(calls) == n  # each shard hashed once in this process
    _swap_in_other_labels(ds)  # new size and mtime: hashed again, and refused
    with pytest.raises(CorruptShardError):
        open_dataset(str(ds))
    assert len(calls) == n + 1


@pytest.mark.parametrize("edit, words", [
    (lambda m: "{not json", ["manifest.json", "not valid JSON"]),
    (lambda m: json.dumps([1, 2]), ["not a brsbench dataset manifest"]),
    (lambda m: json.dumps({**m, "shards": [{"file": "../../etc/passwd", "bytes": 1,
                                            "sha256": "0"}]}), ["shards[0]", "not a shard"]),
    (lambda m: json.dumps({k: v for k, v in m.items() if k != "dataset_hash"}),
     ["dataset_hash"]),
    (lambda m: json.dumps({**m, "shards": m["shards"] + m["shards"][:1],
                           "rows": m["rows"] + m["shards"][0]["rows"]}),
     ["more than once"]),
    (lambda m: json.dumps({**m, "rows": m["rows"] + 1}), ["rows"]),
    (lambda m: json.dumps({k: v for k, v in m.items() if k != "name"}), ["name"]),
])
def test_a_damaged_manifest_is_named(tiny_dir, tmp_path, edit, words):
    ds = _copy(tiny_dir, tmp_path)
    man = json.loads((ds / "manifest.json").read_text())
    (ds / "manifest.json").write_text(edit(man))
    with pytest.raises(CorruptShardError) as info:
        open_dataset(str(ds))
    for w in words:
        assert w in str(info.value)


def test_an_unfinished_dataset_names_its_key_and_both_writers(tiny_dir, tmp_path):
    ds = _copy(tiny_dir, tmp_path)
    (ds / "manifest.json").unlink()
    with pytest.raises(FileNotFoundError) as info:
        R.read_manifest(str(ds), "split.test_dir")
    msg = str(info.value)
    assert "split.test_dir=" in msg and "brsbench-import" in msg and "brsbench-generate" in msg
    with pytest.raises(ValueError, match="split.test_dir is not set"):
        R.read_manifest("???", "split.test_dir")


def test_a_later_process_reads_the_remembered_sha256_until_the_file_changes(
        tiny_dir, tmp_path, monkeypatch, hashed):
    import os

    ds = _copy(tiny_dir, tmp_path)
    calls = hashed
    n = len(json.loads((ds / "manifest.json").read_text())["shards"])
    open_dataset(str(ds))
    assert len(calls) == n
    monkeypatch.setattr(R, "_VERIFIED", {})  # a new process: only the disk remembers
    open_dataset(str(ds))
    assert len(calls) == n
    # a shard rewritten with other bytes of the same size, its modification time set back:
    # its status-change time moves, so it is hashed again and refused
    name = json.loads((ds / "manifest.json").read_text())["shards"][0]["file"]
    shard = ds / name
    st = shard.stat()
    data = bytearray(shard.read_bytes())
    data[len(data) // 2] ^= 0xFF
    shard.write_bytes(bytes(data))
    os.utime(shard, ns=(st.st_atime_ns, st.st_mtime_ns))
    monkeypatch.setattr(R, "_VERIFIED", {})
    with pytest.raises(CorruptShardError, match="sha256"):
        open_dataset(str(ds))
    assert len(calls) == n + 1
    monkeypatch.setenv("BRSBENCH_CACHE_DIR", "off")  # nothing remembered: every file hashed
    monkeypatch.setattr(R, "_VERIFIED", {})
    with pytest.raises(CorruptShardError):
        open_dataset(str(ds))
    assert len(calls) == 2 * n + 1


def test_a_shard_whose_row_count_is_not_the_manifests_is_refused(tiny_dir, tmp_path):
    ds = _copy(tiny_dir, tmp_path)
    man = json.loads((ds / "manifest.json").read_text())
    man["shards"][0]["rows"] += 1
    man["shards"][1]["rows"] -= 1
    (ds / "manifest.json").write_text(json.dumps(man))
    with pytest.raises(CorruptShardError, match="rows"):
        open_dataset(str(ds), checksum=False)


def test_a_cache_folder_others_may_write_to_is_not_trusted(tiny_dir, tmp_path, monkeypatch,
                                                          hashed):
    import os

    cache = tmp_path / "shared-cache"
    cache.mkdir()
    os.chmod(cache, 0o777)
    monkeypatch.setenv("BRSBENCH_CACHE_DIR", str(cache))
    ds = _copy(tiny_dir, tmp_path)
    calls = hashed
    open_dataset(str(ds))
    monkeypatch.setattr(R, "_VERIFIED", {})
    open_dataset(str(ds))
    n = len(json.loads((ds / "manifest.json").read_text())["shards"])
    assert len(calls) == 2 * n  # nothing read from (or written to) a folder anyone may write
    assert not any(p.is_file() for p in cache.rglob("*"))
