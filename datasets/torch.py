"""A torch ``IterableDataset`` over the shards: ``(tensor[n_channels, window], labels)``.

Each DataLoader worker reads its own share of the shards (row groups when there are fewer
shards than workers), one row group at a time. A row group's signals become one float32 array
with a single copy (none for a single channel: the Arrow buffer itself); label columns are
zero-copy views. Per-window items are views into that array.
"""

from __future__ import annotations

import os
import warnings
from typing import Any, Iterator, Sequence

import numpy as np
import pyarrow as pa
import torch
from torch.utils.data import IterableDataset, get_worker_info

from brsbench.errors import CorruptShardError, UserError
from brsbench.files import atomic_path

from .read import dataset_meta, open_dataset, read_table, windows_array

DEFAULT_LABELS = ("defect", "defect_mm", "size_class", "speed_rpm", "snr_db", "sim_id")


def _tensor(a: np.ndarray) -> torch.Tensor:
    """A tensor sharing an Arrow buffer: read-only memory, which torch warns about; the tensors
    are handed out for reading (a model's input), so the warning says nothing here."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="The given NumPy array is not writable")
        return torch.from_numpy(a)


def _column_tensor(col: pa.ChunkedArray) -> Any:
    arr = col.combine_chunks()
    if pa.types.is_string(arr.type):
        return arr.to_pylist()
    if pa.types.is_boolean(arr.type):
        if arr.null_count:  # an imported recording of unknown condition: its defect is null
            return arr.to_pylist()
        return torch.from_numpy(arr.to_numpy(zero_copy_only=False))
    return _tensor(arr.to_numpy(zero_copy_only=True))


def _signals(table: pa.Table, channels: Sequence[str]) -> np.ndarray:
    if len(channels) == 1:  # the Arrow buffer itself, reshaped
        col = table.column(channels[0]).combine_chunks()
        w = col.type.list_size
        flat = col.values.to_numpy(zero_copy_only=True)
        return flat[col.offset * w:(col.offset + table.num_rows) * w].reshape(-1, 1, w)
    return windows_array(table, channels)


class ShardedWindows(IterableDataset):
    """Windows of a brsbench dataset for torch.

    ``channels``: which signal columns (default: all); ``labels``: which label columns come with
    each window; ``filter``: a ``pyarrow.dataset`` expression on label columns (for example
    ``pc.field("snr_db") >= 0``), applied before any signal is decoded; ``batch_size``: yield
    ready batches (``(tensor[b, n_channels, window], {label: tensor[b]})``) instead of single
    windows, which skips the DataLoader's per-item collation; ``shuffle``: shuffle row groups and
    the rows within them, differently each epoch (``set_epoch``), reproducibly from ``seed``.

    ``cache_dir``: decode each shard once into an uncompressed Arrow IPC file there
    (``<cache_dir>/<dataset hash>/part-....arrow``) and memory-map it on every later read. Parquet
    stores a fixed-size list with a repetition level per value, and decoding those caps a core
    at about 55,000 windows per channel per second (apache/arrow#34510); a mapped Arrow file is
    read with no decoding and no copy.
    """

    def __init__(self, path: str, channels: Sequence[str] | None = None,
                 labels: Sequence[str] = DEFAULT_LABELS, filter: Any = None,
                 batch_size: int | None = None, shuffle: bool = False, seed: int = 0,
                 cache_dir: str | None = None):
        ds = open_dataset(path)
        meta = dataset_meta(ds)
        self.path = path
        self.channels = list(channels or meta["channels"])
        unknown = sorted(set(self.channels) - set(meta["channels"]))
        if unknown:
            raise UserError(f"channels {unknown} are not in {path}; it has {meta['channels']}")
        missing = sorted(set(labels) - set(ds.schema.names) | set(labels) & set(meta["channels"]))
        if missing:
            raise UserError(f"labels {missing} are not label columns of {path}")
        self.labels = list(labels)
        self.filter = filter
        self.batch_size = batch_size
        self.shuffle = shuffle
        self.seed = seed
        self.epoch = 0
        self.window = meta["window"]
        self.cache_dir = None if cache_dir is None else \
            os.path.join(os.path.abspath(cache_dir), meta["dataset_hash"])
        self._ds = ds
        frags = list(ds.get_fragments())
        self._files = [frag.path for frag in frags]
        #: rows of each row group of each shard, read from the footers once
        self._group_rows = [[frag.metadata.row_group(rg).num_rows
                             for rg in range(frag.metadata.num_row_groups)] for frag in frags]
        self._units = [(i, rg) for i, rows in enumerate(self._group_rows)
                       for rg in range(len(rows))]

    def set_epoch(self, epoch: int) -> None:
        self.epoch = epoch

    def __len__(self) -> int:
        n = read_table(self._ds, ["sim_id"], self.filter).num_rows
        return n if self.batch_size is None else -(-n // self.batch_size)

    def _my_units(self) -> list[tuple[int, int]]:
        info = get_worker_info()
        wid, nw = (0, 1) if info is None else (info.id, info.num_workers)
        if len(self._files) >= nw:  # whole shards per worker
            files = set(range(len(self._files))[wid::nw])
            units = [u for u in self._units if u[0] in files]
        else:
            units = self._units[wid::nw]
        if self.shuffle:
            rng = np.random.default_rng([self.seed, self.epoch])
            units = [units[i] for i in rng.permutation(len(units))]
        return units

    def _read(self, file_index: int, row_group: int) -> pa.Table:
        if self.cache_dir is not None:
            return self._read_cached(file_index, row_group)
        frag = self._fragment(file_index)
        piece = frag.subset(row_group_ids=[row_group])
        try:
            return piece.to_table(columns=self.channels + self.labels, filter=self.filter)
        except (pa.ArrowException, OSError) as err:
            raise CorruptShardError(f"shard {frag.path} (row group {row_group}) failed to read: "
                                    f"{err}") from None

    def _fragment(self, file_index: int):
        return next(f for f in self._ds.get_fragments() if f.path == self._files[file_index])

    def _cache_path(self, file_index: int) -> str:
        name = self._files[file_index].rsplit("/", 1)[-1][:-len(".parquet")] + ".arrow"
        return os.path.join(self.cache_dir, name)

    def _read_cached(self, file_index: int, row_group: int) -> pa.Table:
        """Row group ``row_group`` of a shard from its Arrow cache, which holds exactly one
        record batch per row group. (A row group read from Parquet arrives as several batches
        above 131,072 rows; batch index and row-group index must not be confused.)"""
        path = self._cache_path(file_index)
        rows = self._group_rows[file_index]
        reader = self._open_cache(path) if os.path.exists(path) else None
        if reader is None or reader.num_record_batches != len(rows):
            self._build_cache(self._fragment(file_index), path)  # absent, or an older layout
            reader = self._open_cache(path)
        batch = reader.get_batch(row_group)
        if batch.num_rows != rows[row_group]:
            raise CorruptShardError(f"the Arrow cache {path} of shard {self._files[file_index]} "
                                    f"does not match it (row group {row_group}); delete "
                                    f"{self.cache_dir}")
        table = pa.Table.from_batches([batch]).select(self.channels + self.labels)
        return table if self.filter is None else table.filter(self.filter)

    @staticmethod
    def _open_cache(path: str):
        return pa.ipc.open_file(pa.memory_map(path, "r"))

    def _build_cache(self, frag, path: str) -> None:
        """Decode the whole shard once, one row group to one record batch."""
        os.makedirs(self.cache_dir, exist_ok=True)
        schema = self._ds.schema
        try:
            with atomic_path(path) as tmp:  # a worker never maps a partial file
                with pa.OSFile(tmp, "wb") as sink, pa.ipc.new_file(sink, schema) as writer:
                    for rg in range(frag.metadata.num_row_groups):
                        table = frag.subset(row_group_ids=[rg]).to_table(schema=schema)
                        batches = table.combine_chunks().to_batches()
                        writer.write_batch(batches[0] if batches else
                                           pa.RecordBatch.from_pylist([], schema=schema))
        except (pa.ArrowException, OSError) as err:
            raise CorruptShardError(f"shard {frag.path} failed to read: {err}") from None

    def __iter__(self) -> Iterator:
        rng = np.random.default_rng([self.seed, self.epoch, 1])
        for file_index, rg in self._my_units():
            table = self._read(file_index, rg)
            n = table.num_rows
            if n == 0:
                continue
            x = _tensor(_signals(table, self.channels))
            lab = {name: _column_tensor(table.column(name)) for name in self.labels}
            order = rng.permutation(n) if self.shuffle else None
            if order is not None:
                idx = torch.from_numpy(order)
                x = x[idx]
                lab = {k: (v[idx] if isinstance(v, torch.Tensor) else [v[i] for i in order])
                       for k, v in lab.items()}
            if self.batch_size:
                for s in range(0, n, self.batch_size):
                    yield x[s:s + self.batch_size], {k: v[s:s + self.batch_size]
                                                     for k, v in lab.items()}
            else:
                for i in range(n):
                    yield x[i], {k: v[i] for k, v in lab.items()}
