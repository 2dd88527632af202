"""The one dataset writer: rows -> shards -> manifest, for every producer of rows.

A producer (``write.write_dataset``: simulations; ``importer.import_recordings``: real
recordings) builds label rows (``schema.label_row``) and windows, and hands them to the pieces
here, which alone know the layout (``shards``):

- :class:`Rows` gathers the rows of one row group, a block of windows per label row;
- :class:`ShardFile` writes one shard under a hidden temporary name, hashed as it is written,
  and commits it: its record first, then the move into place, so a shard never stands
  unrecorded;
- :func:`check_target` refuses an ``out_dir`` holding another dataset (or anyone's files)
  unless overwrite=true, reading only JSON;
- :func:`commit_all` replaces a previous dataset by staged shards at once (the importer, and
  any producer that checks everything before touching ``out_dir``); a producer that writes its
  shards as separate jobs (``write``) commits each as it completes, and whichever job finds
  every shard present calls :func:`clear_other_layout` and writes the manifest;
- :func:`manifest` and :func:`write_manifest` write the manifest, always last: it marks the
  dataset complete.

A third producer (real healthy windows beside simulated defects, say) builds rows and calls
these, copying nothing.
"""

from __future__ import annotations

import hashlib
import re
from typing import Any, Iterable, Sequence

import numpy as np
import pyarrow as pa
import pyarrow.fs as pafs
import pyarrow.parquet as pq

import brsbench
from brsbench.errors import DatasetExistsError
from brsbench.files import temp_name

from . import shards as S
from .schema import LABELS, SCHEMA_VERSION
from .stats import STATS

#: a shard's or a shard record's file name
SHARD_RE = re.compile(r"^part-\d{5}-of-\d{5}\.(parquet|json)$")


class Rows:
    """The rows of one row group: blocks of windows that share a label row, built into
    columns with one numpy op per column.

    ``extra``: the label columns after the fixed ones (``schema.extra_labels``), each a key of
    every label row.
    """

    def __init__(self, channels: Sequence[str], window: int,
                 extra: Sequence[tuple[str, pa.DataType]] = ()):
        self.channels, self.window, self.extra = list(channels), window, list(extra)
        self.blocks: list[dict] = []  # the label row of each block
        self.counts: list[int] = []  # and its number of windows
        self.per_window: list[dict] = []  # and its columns that differ by window
        self.signals: dict[str, list] = {c: [] for c in self.channels}

    @property
    def n(self) -> int:
        return sum(self.counts)

    def add(self, labels: dict, signals: Sequence[np.ndarray],
            per_window: dict | None = None) -> int:
        """One block: a label row and a signal per channel (in ``channels`` order), cut into
        the whole windows it holds; returns their number. ``per_window``: label columns whose
        value differs by window (an array of one value per window each), over the label row's."""
        w = self.window
        nw = min(x.shape[-1] for x in signals) // w
        for name, x in zip(self.channels, signals):
            self.signals[name].append(x[:nw * w])
        self.blocks.append(labels)
        self.counts.append(nw)
        self.per_window.append({k: np.asarray(v)[:nw] for k, v in (per_window or {}).items()})
        return nw

    def table(self, schema: pa.Schema) -> pa.Table:
        w = self.window
        counts = np.asarray(self.counts)
        cols = []
        for name in self.channels:
            flat = np.concatenate(self.signals[name]).astype(np.float32, copy=False)
            cols.append(pa.FixedSizeListArray.from_arrays(pa.array(flat), w))
        for name, typ in [(n, t) for n, t, _ in LABELS] + self.extra:
            if name == "window_index":
                vals = np.concatenate([np.arange(c, dtype=np.int32) for c in counts])
            elif any(name in pw for pw in self.per_window):
                dtype = object if pa.types.is_string(typ) else typ.to_pandas_dtype()
                vals = np.concatenate([
                    np.asarray(pw[name], dtype=dtype) if name in pw
                    else np.repeat(np.array([b[name]], dtype=dtype), c)
                    for b, pw, c in zip(self.blocks, self.per_window, counts)])
            else:
                per_block = [b[name] for b in self.blocks]
                # a None is a null (an imported recording of unknown condition's defect)
                dtype = (object if pa.types.is_string(typ) or any(v is None for v in per_block)
                         else typ.to_pandas_dtype())
                vals = np.repeat(np.array(per_block, dtype=dtype), counts)
            cols.append(pa.array(vals, type=typ))
        return pa.Table.from_arrays(cols, schema=schema)


class _HashingSink:
    """A file-like sink that hashes and counts the bytes it passes to a pyarrow stream, so a
    shard's sha256 needs no second read."""

    def __init__(self, inner):
        self.inner, self.sha, self.size, self.closed = inner, hashlib.sha256(), 0, False

    def write(self, data) -> int:
        view = memoryview(data)
        self.sha.update(view)
        self.size += view.nbytes
        self.inner.write(view)
        return view.nbytes

    def tell(self) -> int:
        return self.size

    def flush(self) -> None:
        self.inner.flush()

    def close(self) -> None:
        if not self.closed:
            self.inner.close()
            self.closed = True

    def writable(self) -> bool:
        return True


class ShardFile:
    """One shard being written: a hidden temporary file, hashed as it is written.

    ``parquet``: the ``pyarrow.parquet.ParquetWriter`` options of the producer (compression,
    dictionaries, statistics); a shard's bytes are a function of its rows and these.
    """

    def __init__(self, loc: S.Location, index: int, count: int, schema: pa.Schema,
                 h: str, parquet: dict | None = None):
        self.loc, self.index, self.count, self.h = loc, index, count, h
        self.final = S.shard_path(loc, index, count)
        self.tmp = temp_name(self.final)
        self.rows = 0
        self.simulations = 0
        self.record: dict | None = None
        # an interrupted writer's temporaries, never a live one's
        S.remove_temps(loc, S.shard_name(index, count), S.STALE_TEMP_S)
        loc.fs.create_dir(loc.path(S.DATA_DIR), recursive=True)
        self.sink = _HashingSink(loc.fs.open_output_stream(self.tmp))
        self.writer = pq.ParquetWriter(self.sink, schema, write_page_checksum=True,
                                       **(parquet or {}))

    def write(self, table: pa.Table, simulations: int) -> None:
        """A row group of ``simulations`` groups (``sim_id``s)."""
        self.writer.write_table(table)
        self.rows += table.num_rows
        self.simulations += simulations

    def close(self) -> dict:
        """Close the file; returns its record (rows, bytes, sha256, the dataset's hash)."""
        self.writer.close()
        self.sink.close()
        self.record = {"file": f"{S.DATA_DIR}/{S.shard_name(self.index, self.count)}",
                       "index": self.index, "n_shards": self.count, "rows": self.rows,
                       "simulations": self.simulations, "bytes": self.sink.size,
                       "sha256": self.sink.sha.hexdigest(), "dataset_hash": self.h}
        return self.record

    def commit(self, skip_verified: bool = False) -> bool:
        """Record, then move into place: a shard never stands unrecorded.

        With ``skip_verified``, another job may write the same shard at the same time (a
        cluster retry, a double submission): whichever comes second finds the shard in place,
        verified against its record, drops its own copy and returns False (skipped); the
        bytes are the same, since a shard is a function of the config alone.
        """
        if self.record is None:
            self.close()
        if skip_verified and verified(self.loc, self.index, self.count, self.h):
            self.discard()
            return False
        S.write_json_atomic(self.loc, S.record_path(self.loc, self.index, self.count),
                            self.record)
        try:
            self.loc.fs.move(self.tmp, self.final)
        except OSError:
            if skip_verified and verified(self.loc, self.index, self.count, self.h):
                self.discard()  # the other job moved first
                return False
            raise
        return True

    def discard(self) -> None:
        try:
            self.writer.close()
        finally:
            self.sink.close()
            if S.exists(self.loc, self.tmp):
                try:
                    self.loc.fs.delete_file(self.tmp)
                except FileNotFoundError:  # removed in between by another job's clean-up
                    pass


def verified(loc: S.Location, index: int, count: int, h: str) -> bool:
    """A shard already written for the dataset ``h`` whose file matches its record's sha256."""
    rec_path = S.record_path(loc, index, count)
    if not S.exists(loc, rec_path):
        return False
    rec = S.read_json(loc, rec_path)
    return rec.get("dataset_hash") == h and S.verify_record(loc, rec, checksum=True)


# --------------------------------------------------------------------------- the target


def _present(loc: S.Location) -> list[str]:
    """The files under ``out_dir`` that a writer writes or replaces (relative names): the
    manifest, the card, the statistics, and every visible file of ``data/`` and ``_shards/``."""
    out = [n for n in (S.MANIFEST, S.CARD, STATS) if S.exists(loc, loc.path(n))]
    for sub in (S.DATA_DIR, S.RECORDS_DIR):
        for p in S.list_files(loc, sub):
            base = p.rsplit("/", 1)[1]
            if not base.startswith("."):
                out.append(f"{sub}/{base}")
    return out


def _json_of(loc: S.Location, rel: str) -> dict | None:
    """A manifest or shard record of ours; None when the file is not one (unreadable, not
    JSON, another format)."""
    try:
        obj = S.read_json(loc, loc.path(rel))
    except (OSError, ValueError, pa.ArrowException):
        return None
    if not isinstance(obj, dict) or not isinstance(obj.get("dataset_hash"), str):
        return None
    if rel == S.MANIFEST and obj.get("format") != S.FORMAT:
        return None
    return obj


def _is_card(loc: S.Location, rel: str) -> bool:
    """Whether ``rel`` (README.md) is a dataset card a brsbench writer made: front matter
    holding a ``brsbench:`` block with its dataset hash."""
    try:
        with loc.fs.open_input_stream(loc.path(rel)) as f:
            head = f.read(1 << 16).decode("utf-8", errors="replace")
    except (OSError, pa.ArrowException):
        return False
    if not head.startswith("---"):
        return False
    front = head.split("\n---", 1)[0]
    return "\nbrsbench:\n" in front and "dataset_hash:" in front


def _check_own_card(loc: S.Location, present: list[str]) -> None:
    """``overwrite`` replaces the dataset's own files only: a README.md there that is not a
    brsbench card (a user's notes) is refused rather than replaced by the card."""
    if S.CARD in present and not _is_card(loc, S.CARD):
        raise DatasetExistsError(
            f"out_dir={loc.uri!r} holds a {S.CARD} that is not a brsbench dataset card (someone's "
            "own file); overwrite=true replaces only the dataset's own files and the card would "
            f"take its name: move it, or pick another out_dir")


def check_target(loc: S.Location, h: str, overwrite: bool, n_shards: int | None = None,
                 what: str = "this dataset") -> None:
    """Refuse an ``out_dir`` holding anything but the dataset ``h`` (or an unfinished write of
    it: its shard records and no manifest yet), unless ``overwrite``. ``n_shards``: a
    producer whose hash leaves the shard count out names it, and a complete dataset in
    another count of shards is another dataset. Only JSON is read; nothing is changed (a
    local folder that is not there yet is made and taken back, to refuse by the key one that
    cannot be)."""
    if loc.fs.get_file_info(loc.root).type == pafs.FileType.File:
        raise NotADirectoryError(f"out_dir={loc.uri!r} is a file; pass a folder to write the "
                                 "dataset in")
    if isinstance(loc.fs, pafs.LocalFileSystem):  # where the folder would be made: writable?
        import os

        base = loc.root
        while not os.path.exists(base) and os.path.dirname(base) != base:
            base = os.path.dirname(base)
        if not os.path.isdir(base) or not os.access(base, os.W_OK | os.X_OK):
            raise PermissionError(f"out_dir={loc.uri!r}: {base} is not a folder this user can "
                                  "write in; pass an out_dir you can write")
        if not os.path.exists(loc.root):  # tried and taken back: nothing is left of it
            made = []
            try:
                p = loc.root
                while not os.path.exists(p):
                    made.append(p)
                    p = os.path.dirname(p)
                for d in reversed(made):
                    os.mkdir(d)
            except OSError as err:
                raise PermissionError(f"out_dir={loc.uri!r} cannot be made ({err.strerror or err}"
                                      "); pass an out_dir you can write") from None
            finally:  # another shard's job may have begun writing in it since: then it stays
                for d in made:
                    try:
                        os.rmdir(d)
                    except OSError:
                        break
    present = _present(loc)
    if overwrite:
        _check_own_card(loc, present)
    if overwrite or not present:
        return
    man = _json_of(loc, S.MANIFEST) if S.MANIFEST in present else None
    man_hash = man["dataset_hash"] if man else None
    recs = {}
    for rel in present:
        if rel.startswith(S.RECORDS_DIR + "/"):
            rec = _json_of(loc, rel)
            recs[rel] = rec["dataset_hash"] if rec else None
    ours = man_hash == h if S.MANIFEST in present else bool(recs)
    layout = man is None or n_shards is None or man.get("n_shards") == n_shards
    if ours and layout and all(v == h for v in recs.values()):
        return
    if man_hash is not None and man_hash != h:
        found = f"another dataset (hash {man_hash}, made from another config)"
    elif man_hash == h and not layout:
        found = (f"this dataset in {man.get('n_shards')} shards (another config: this one is "
                 f"in shard.count={n_shards}; rerun with shard.count={man.get('n_shards')} to "
                 "keep it)")
    elif S.MANIFEST in present and man_hash is None:
        found = f"a {S.MANIFEST} that is not a brsbench manifest"
    elif any(v not in (None, h) for v in recs.values()):
        found = ("the shards of another dataset (hash "
                 f"{', '.join(sorted({v for v in recs.values() if v not in (None, h)}))}, made "
                 "from another config)")
    else:
        found = (f"files of no finished dataset of this config ({', '.join(present[:4])}"
                 f"{f' and {len(present) - 4} more' if len(present) > 4 else ''}: another's, "
                 "or a shard record that cannot be read)")
    raise DatasetExistsError(f"out_dir={loc.uri!r} holds {found}, not {what} (dataset hash "
                             f"{h}); pick another out_dir, or pass overwrite=true to replace it")


def retire_manifest(loc: S.Location, h: str | None = None) -> None:
    """Remove the manifest (unless it is the dataset ``h``'s) before any shard is replaced:
    the directory must never read as complete while it holds shards of two datasets."""
    man = loc.path(S.MANIFEST)
    if S.exists(loc, man) and (h is None or S.read_json(loc, man).get("dataset_hash") != h):
        loc.fs.delete_file(man)


def clear_other_layout(loc: S.Location, keep: Iterable[str]) -> None:
    """Remove the shards and records of a replaced dataset: every shard-named file of
    ``data/`` and ``_shards/`` (``part-NNNNN-of-NNNNN``) but the shards ``keep`` (file names)
    and their records. Anyone else's file there stays."""
    keep = set(keep)
    keep |= {n[:-len(".parquet")] + ".json" for n in keep}
    for sub in (S.DATA_DIR, S.RECORDS_DIR):
        for p in S.list_files(loc, sub):
            name = p.rsplit("/", 1)[1]
            if SHARD_RE.match(name) and name not in keep:
                loc.fs.delete_file(p)


def _read_bytes(loc: S.Location, path: str) -> bytes | None:
    if not S.exists(loc, path):
        return None
    with loc.fs.open_input_stream(path) as fh:
        return fh.read()


def commit_all(loc: S.Location, files: Sequence[ShardFile]) -> None:
    """Replace whatever ``out_dir`` held by the closed shards ``files`` (staged under their
    temporary names): the manifest goes first, then each shard's record and move, then the
    previous layout's files and statistics. An error before the first shard is moved into
    place (a full disk, an interrupt) puts the previous manifest and the record the first
    commit overwrote back, so the previous dataset reads as it did; after it, the folder holds
    no manifest and reads as unfinished until the command is run again. The caller discards
    the temporaries on any error."""
    man = loc.path(S.MANIFEST)
    first = S.record_path(loc, files[0].index, files[0].count) if files else None
    saved = {p: _read_bytes(loc, p) for p in (man, first) if p is not None}
    retire_manifest(loc)
    moved = 0
    try:
        for f in files:
            f.commit()
            moved += 1
    except BaseException:
        if moved == 0:
            for path, data in saved.items():
                if data is not None:
                    S.write_bytes_atomic(loc, path, data)
                elif S.exists(loc, path):
                    loc.fs.delete_file(path)
        raise
    clear_other_layout(loc, [S.shard_name(f.index, f.count) for f in files])
    S.remove_temps(loc, older_than_s=S.STALE_TEMP_S)  # an interrupted writer's leftovers
    if S.exists(loc, loc.path(STATS)):
        loc.fs.delete_file(loc.path(STATS))  # the previous dataset's summary


# --------------------------------------------------------------------------- the manifest


def manifest(name: str, h: str, records: Sequence[dict], command: str | None, config: dict,
             simulations: int | None = None, **extra: Any) -> dict:
    """The manifest of a complete dataset: its shards' records (rows, bytes, sha256), the
    command and the content config; ``extra`` adds a producer's keys (an import's sources)."""
    return {"format": S.FORMAT, "schema_version": SCHEMA_VERSION,
            "generator_version": brsbench.__version__, "name": name, "dataset_hash": h,
            "n_shards": len(records), "rows": sum(r["rows"] for r in records),
            "simulations": (sum(r["simulations"] for r in records) if simulations is None
                            else simulations),
            "shards": [{k: r[k] for k in ("file", "rows", "simulations", "bytes", "sha256")}
                       for r in records],
            **extra, "command": command, "config": config}


def write_manifest(loc: S.Location, man: dict) -> None:
    """The manifest marks the dataset complete, so it comes last."""
    S.write_json_atomic(loc, loc.path(S.MANIFEST), man)
