"""Does the torch reader yield every window once, across workers, with its labels?"""

import pyarrow.compute as pc
import pytest
import torch
from torch.utils.data import DataLoader

from brsbench.datasets import load_windows, open_dataset
from brsbench.datasets.torch import ShardedWindows


def _key(lab, i=None):
    get = (lambda v: v.item()) if i is None else (lambda v: v[i].item())
    return (get(lab["sim_id"]), get(lab["snr_db"]), get(lab["window_index"]))


LABELS = ("sim_id", "snr_db", "window_index", "defect")


def _all(tiny_dir):
    x, lab = load_windows(tiny_dir)
    lab = lab.to_pydict()
    return {(s, n, w): x[i] for i, (s, n, w) in
            enumerate(zip(lab["sim_id"], lab["snr_db"], lab["window_index"]))}


def test_items_are_windows_with_labels(tiny_dir):
    ref = _all(tiny_dir)
    items = list(ShardedWindows(tiny_dir, labels=LABELS))
    assert len(items) == len(ref) == 32
    x, lab = items[0]
    assert x.shape == (2, 2048) and x.dtype == torch.float32
    assert lab["defect"].dtype == torch.bool
    for x, lab in items:
        assert torch.equal(x, torch.from_numpy(ref[_key(lab)]))


@pytest.mark.filterwarnings("ignore:This DataLoader will create")
@pytest.mark.parametrize("workers", [2, 3])
def test_workers_share_the_shards_without_overlap(tiny_dir, workers):
    dl = DataLoader(ShardedWindows(tiny_dir, labels=LABELS), batch_size=5, num_workers=workers)
    seen = [_key(lab, i) for _, lab in dl for i in range(len(lab["sim_id"]))]
    assert len(seen) == len(set(seen)) == 32


def test_batches_filter_channels_and_shuffle(tiny_dir):
    ds = ShardedWindows(tiny_dir, channels=["acc_y4"], labels=LABELS, batch_size=4,
                        filter=pc.field("snr_db") == 0.0, shuffle=True, seed=3)
    batches = list(ds)
    assert all(b[0].shape[1:] == (1, 2048) for b in batches)
    keys = [_key(lab, i) for _, lab in batches for i in range(len(lab["sim_id"]))]
    assert len(keys) == 16 and {k[1] for k in keys} == {0.0}
    again = [_key(lab, i) for _, lab in ShardedWindows(
        tiny_dir, channels=["acc_y4"], labels=LABELS, batch_size=4,
        filter=pc.field("snr_db") == 0.0, shuffle=True, seed=3) for i in range(len(lab["sim_id"]))]
    assert keys == again  # reproducible
    ds.set_epoch(1)
    other = [_key(lab, i) for _, lab in ds for i in range(len(lab["sim_id"]))]
    assert sorted(other) == sorted(keys) and other != keys
    ref = _all(tiny_dir)
    for x, lab in batches:
        for i in range(x.shape[0]):
            assert torch.equal(x[i, 0], torch.from_numpy(ref[_key(lab, i)][1]))
    assert len(ds) == 4


def test_bad_arguments(tiny_dir):
    with pytest.raises(ValueError, match="acc_z9"):
        ShardedWindows(tiny_dir, channels=["acc_z9"])
    with pytest.raises(ValueError, match="colour"):
        ShardedWindows(tiny_dir, labels=["colour"])


def test_open_dataset_checks_the_schema(tiny_dir):
    ds = open_dataset(tiny_dir)
    assert ds.count_rows() == 32


def test_arrow_cache_gives_the_same_windows(tiny_dir, tmp_path):
    plain = list(ShardedWindows(tiny_dir, labels=LABELS, batch_size=3))
    cached = list(ShardedWindows(tiny_dir, labels=LABELS, batch_size=3,
                                 cache_dir=str(tmp_path / "cache")))
    again = list(ShardedWindows(tiny_dir, labels=LABELS, batch_size=3,  # now mapped
                                cache_dir=str(tmp_path / "cache"),
                                filter=pc.field("defect")))
    files = sorted(p.name for p in (tmp_path / "cache").rglob("*.arrow"))
    assert files == ["part-00000-of-00002.arrow", "part-00001-of-00002.arrow"]
    assert len(plain) == len(cached)
    for (xa, la), (xb, lb) in zip(plain, cached):
        assert torch.equal(xa, xb) and all(torch.equal(la[k], lb[k]) for k in LABELS)
    assert sum(x.shape[0] for x, _ in again) == 24
    assert all(bool(lab["defect"].all()) for _, lab in again)


def test_arrow_cache_maps_row_groups_above_one_record_batch(tmp_path):
    # Parquet hands a row group of more than 131,072 rows back as several record batches;
    # the cache must still return each row group's own rows, in order. One simulation of
    # 0.5 s cut into 16-sample windows at 20 SNRs gives 16,000 rows, nine per row group
    # 144,000, in one shard.
    from tinyset import tiny

    snrs = [float("inf")] + [float(v) for v in range(-9, 10)]
    out = tmp_path / "big"
    tiny(out, window=16, duration_s=0.5, channels=["acc_y4"], batch_size=9, stats=False,
         sweep={"speed_rpm": [4000.0, 5000.0, 6000.0], "defect_mm": [0.0, 0.15, 0.3, 0.6],
                "clearance_um": [1.0], "snr_db": snrs}, shard={"count": 1})
    import pyarrow.parquet as pq

    meta = pq.ParquetFile(next((out / "data").glob("*.parquet"))).metadata
    assert meta.row_group(0).num_rows == 144_000 > 131_072
    def keys(lab):
        return [lab[k].tolist() for k in ("sim_id", "snr_db", "window_index")]

    ref = [(x.clone(), keys(lab)) for x, lab in
           ShardedWindows(str(out), labels=LABELS, batch_size=50_000)]
    for _ in range(2):  # the first pass builds the cache, the second maps it
        got = [(x, keys(lab)) for x, lab in
               ShardedWindows(str(out), labels=LABELS, batch_size=50_000,
                              cache_dir=str(tmp_path / "cache"))]
        assert len(got) == len(ref)
        for (xa, ka), (xb, kb) in zip(got, ref):
            assert ka == kb and torch.equal(xa, xb)
