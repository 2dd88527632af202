"""Read a dataset: checked against its manifest and schema, corrupt shards named.

``open_dataset(path)`` returns a ``pyarrow.dataset.Dataset`` over the shards; projecting label
columns reads no signal (each channel is its own column). What is read is what was written:
every shard's size and sha256 are checked against the manifest when the dataset is opened, so
a shard replaced by another valid shard is refused by name. Each version of a file is hashed
once (in parallel over the cores): remembered in the process, and for local files across
processes by the file's identity, inode and status-change time included (``sha256s``); page
checksums, written with every shard, are verified on read, so flipped bytes fail
loudly; ``read_table`` and the torch reader name the shard that failed.
"""

from __future__ import annotations

import hashlib
import json
import os
from typing import Any, Sequence

import numpy as np
import pyarrow as pa
import pyarrow.dataset as pads
import pyarrow.fs as pafs
import pyarrow.parquet as pq

from brsbench.errors import CorruptShardError, UserError
from brsbench.files import write_text_atomic

from . import shards as S
from .schema import META_KEY, check_schema


def read_manifest(path: str, key: str = "data_dir") -> tuple[S.Location, dict]:
    """The dataset's location and manifest; ``key`` names the setting that gave ``path`` in
    the messages (``data_dir``, ``split.test_dir``)."""
    loc = S.locate(path, key)
    man = loc.path(S.MANIFEST)
    if not S.exists(loc, man):
        kind = loc.fs.get_file_info(loc.root).type
        if kind != pafs.FileType.Directory:
            raise FileNotFoundError(
                f"{key}={path!r}: " + ("no such folder" if kind == pafs.FileType.NotFound
                                       else "a file, not a dataset's folder")
                + "; give the folder of a dataset made by brsbench-generate or brsbench-import")
        recs = S.records(loc)
        raise FileNotFoundError(
            f"{key}={path!r} has no {S.MANIFEST}: it is not a finished brsbench dataset "
            f"({len(recs)} shard(s) recorded so far); rerun the command that made it "
            "(brsbench-generate or brsbench-import, its card's or shell's history says which) "
            "with the same config to finish it")
    try:
        manifest = S.read_json(loc, man)
    except (ValueError, UnicodeDecodeError) as err:
        raise CorruptShardError(f"{key}={path!r}: {S.MANIFEST} is not valid JSON ({err}); "
                                "the dataset is damaged: rewrite it") from None
    _check_manifest(manifest, f"{key}={path!r}")
    return loc, manifest


def _check_manifest(manifest: Any, where: str) -> None:
    """The manifest's fields that a reader relies on, of their types."""
    fix = "the dataset is damaged or not brsbench's: rewrite it"
    if not isinstance(manifest, dict) or manifest.get("format") != S.FORMAT:
        raise CorruptShardError(f"{where}: {S.MANIFEST} is not a brsbench dataset manifest "
                                f"(format {getattr(manifest, 'get', lambda k: None)('format')!r}"
                                f"); {fix}")
    shards = manifest.get("shards")
    if not isinstance(manifest.get("dataset_hash"), str) or not isinstance(shards, list) \
            or not shards or not isinstance(manifest.get("name"), str) \
            or not isinstance(manifest.get("rows"), int):
        raise CorruptShardError(f"{where}: {S.MANIFEST} lacks its name, dataset_hash, rows or "
                                f"shards; {fix}")
    for i, sh in enumerate(shards):
        ok = (isinstance(sh, dict) and isinstance(sh.get("file"), str)
              and sh["file"].startswith(S.DATA_DIR + "/") and ".." not in sh["file"].split("/")
              and isinstance(sh.get("bytes"), int) and isinstance(sh.get("sha256"), str)
              and isinstance(sh.get("rows"), int))
        if not ok:
            raise CorruptShardError(f"{where}: {S.MANIFEST} shards[{i}] = {sh!r} is not a "
                                    f"shard entry (file under {S.DATA_DIR}/, bytes, sha256); "
                                    f"{fix}")
    files = [sh["file"] for sh in shards]
    if len(set(files)) != len(files):
        twice = sorted({f for f in files if files.count(f) > 1})
        raise CorruptShardError(f"{where}: {S.MANIFEST} lists {twice} more than once (every row "
                                f"would be read twice); {fix}")
    if sum(sh["rows"] for sh in shards) != manifest["rows"]:
        raise CorruptShardError(f"{where}: {S.MANIFEST} says {manifest['rows']} rows and its "
                                f"shards {sum(sh['rows'] for sh in shards)}; {fix}")


#: sha256s computed in this process, by the identity of the file version they are of
_VERIFIED: dict[str, str] = {}


def _identity(loc: S.Location, path: str) -> str | None:
    """What tells one version of a file from another. A local file: its device, inode, size,
    modification and status-change times (no tool can set the last back: writing, replacing or
    touching a file moves it). Elsewhere: its size and modification time; None when the
    filesystem gives no time (then nothing is remembered)."""
    if isinstance(loc.fs, pafs.LocalFileSystem):
        st = os.stat(path)
        return (f"local|{os.path.realpath(path)}|{st.st_dev}|{st.st_ino}|{st.st_size}|"
                f"{st.st_mtime_ns}|{st.st_ctime_ns}")
    info = loc.fs.get_file_info(path)
    if info.mtime_ns is None:
        return None
    return f"{loc.uri}|{path}|{info.size}|{info.mtime_ns}"


def verify_cache_dir() -> str | None:
    """Where the sha256s of local shards are remembered across processes, by their files'
    identities: ``$BRSBENCH_CACHE_DIR`` (``off``: nowhere), else ``$XDG_CACHE_HOME/brsbench``
    or ``~/.cache/brsbench``. A dataset someone else made cannot write there, and a file it
    holds that changes in any way has another identity, so it is hashed again."""
    env = os.environ.get("BRSBENCH_CACHE_DIR")
    if env == "off":
        return None
    base = env or os.path.join(os.environ.get("XDG_CACHE_HOME")
                               or os.path.join(os.path.expanduser("~"), ".cache"), "brsbench")
    return os.path.join(base, "verified-shards")


def _entry(ident: str) -> str | None:
    """The cache file of a file version; None where nothing is remembered: off, not a local
    file, or a cache folder that others may write to (an entry planted there would vouch for
    a tampered shard)."""
    import stat

    d = verify_cache_dir()
    if d is None or not ident.startswith("local|"):
        return None
    for folder in (d, os.path.dirname(d)):  # the entries' folder and the one named
        try:
            if os.stat(folder).st_mode & (stat.S_IWGRP | stat.S_IWOTH):
                return None
        except FileNotFoundError:
            pass
    return os.path.join(d, hashlib.sha256(ident.encode()).hexdigest()[:40])


def _remembered(ident: str) -> str | None:
    path = _entry(ident)
    try:
        with open(path) as fh:  # type: ignore[arg-type]
            who, digest = fh.read().split("\n")[:2]
    except (OSError, TypeError, ValueError):
        return None
    return digest if who == ident and len(digest) == 64 else None


def _remember(ident: str, digest: str) -> None:
    path = _entry(ident)
    if path is None:
        return
    try:
        write_text_atomic(path, f"{ident}\n{digest}\n")
    except OSError:  # a read-only or full cache only costs a later process the hashing
        pass


def sha256s(loc: S.Location, paths: Sequence[str]) -> list[str]:
    """The sha256 of each file, each file version hashed once: remembered in this process,
    and for local files across processes (``verify_cache_dir``); the rest hashed in parallel
    over the cores (hashlib releases the GIL)."""
    from concurrent.futures import ThreadPoolExecutor

    idents = [_identity(loc, p) for p in paths]
    out: list[str | None] = [None] * len(paths)
    todo = []
    for i, ident in enumerate(idents):
        if ident is not None and ident not in _VERIFIED and (known := _remembered(ident)):
            _VERIFIED[ident] = known
        if ident is not None and ident in _VERIFIED:
            out[i] = _VERIFIED[ident]
        else:
            todo.append(i)
    if todo:
        with ThreadPoolExecutor(max_workers=min(len(todo), os.cpu_count() or 1)) as pool:
            digests = list(pool.map(lambda i: S.sha256_of(loc, paths[i]), todo))
        for i, digest in zip(todo, digests):
            out[i] = digest
            # remembered only if the file did not change while it was read
            if idents[i] is not None and _identity(loc, paths[i]) == idents[i]:
                _VERIFIED[idents[i]] = digest
                _remember(idents[i], digest)
    return out  # type: ignore[return-value]


def _format() -> pads.ParquetFileFormat:
    opts = pads.ParquetFragmentScanOptions(page_checksum_verification=True)
    return pads.ParquetFileFormat(default_fragment_scan_options=opts)


def verify_shards(loc: S.Location, manifest: dict, checksum: bool = True) -> None:
    """Every shard of the manifest is there, of its size and sha256 (``checksum``; each file
    version hashed once, ``sha256s``), with a readable footer."""
    for shard in manifest["shards"]:
        path = loc.path(shard["file"])
        if not S.exists(loc, path):
            raise CorruptShardError(f"shard {shard['file']} is missing from {loc.uri}; rerun "
                                    "brsbench-generate with the same config to rewrite it")
        size = S.size_of(loc, path)
        if size != shard["bytes"]:
            raise CorruptShardError(
                f"shard {shard['file']} is {size} bytes, its manifest says {shard['bytes']}: it "
                "is truncated or was replaced; delete it and rerun brsbench-generate")
        try:
            with loc.fs.open_input_file(path) as f:
                footer = pq.read_metadata(f)
            rows = footer.num_rows
            raw = (footer.schema.to_arrow_schema().metadata or {}).get(META_KEY)
            shard_hash = json.loads(raw).get("dataset_hash") if raw is not None else None
        except (pa.ArrowException, OSError, ValueError, AttributeError) as err:
            raise CorruptShardError(f"shard {shard['file']} cannot be read ({err}); delete it "
                                    "and rerun brsbench-generate") from None
        if shard_hash != manifest["dataset_hash"]:  # the footer's, cheap: checksum or not
            raise CorruptShardError(
                f"shard {shard['file']} of {loc.uri} is of another dataset (its footer's dataset "
                f"hash {shard_hash}, the manifest's {manifest['dataset_hash']}): it was copied "
                "in from another dataset; delete it and rerun the command that wrote the dataset")
        if rows != shard["rows"]:
            raise CorruptShardError(f"shard {shard['file']} of {loc.uri} holds {rows} rows, its "
                                    f"manifest says {shard['rows']}: it was replaced or the "
                                    "manifest edited; rerun the command that wrote the dataset")
    if not checksum:
        return
    paths = [loc.path(sh["file"]) for sh in manifest["shards"]]
    for shard, digest in zip(manifest["shards"], sha256s(loc, paths)):
        if digest != shard["sha256"]:
            raise CorruptShardError(f"shard {shard['file']} of {loc.uri} does not match its "
                                    "sha256 in the manifest: it was replaced or damaged; "
                                    "delete it and rerun the command that wrote the dataset")


def open_dataset(path: str, *, checksum: bool = True, key: str = "data_dir") -> pads.Dataset:
    """The dataset at ``path`` (local or URI) as a ``pyarrow.dataset.Dataset``.

    Checks the manifest, each shard's size, sha256 (once per shard file and process;
    ``checksum=False`` skips it, for a reader that has just verified the files) and footer, and
    the schema, raising an error that names any bad shard. ``key`` names the setting that gave
    ``path`` in the messages.
    """
    return open_verified(path, checksum=checksum, key=key)[0]


def content_hash(manifest: dict) -> str:
    """The hash of a dataset's content: of its shards' sha256s, in order (the config hash
    says how it was made; this, what it holds)."""
    blob = "\n".join(sh["sha256"] for sh in manifest["shards"]).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def open_verified(path: str, *, checksum: bool = True, key: str = "data_dir"
                  ) -> tuple[pads.Dataset, dict]:
    """``(dataset, manifest)``: ``open_dataset``'s dataset with the manifest it was verified
    against (read once, so the two cannot disagree)."""
    loc, manifest = read_manifest(path, key)
    verify_shards(loc, manifest, checksum)
    files = [loc.path(s["file"]) for s in manifest["shards"]]
    ds = pads.dataset(files, filesystem=loc.fs, format=_format())
    meta = check_schema(ds.schema, where=path)
    if meta["dataset_hash"] != manifest["dataset_hash"]:
        raise CorruptShardError(f"{path}: the shards' dataset hash {meta['dataset_hash']} is not "
                                f"the manifest's {manifest['dataset_hash']}")
    return ds, manifest


def dataset_meta(ds: pads.Dataset) -> dict:
    """The ``brsbench`` metadata (config, class names, channels, window) of an open dataset."""
    return check_schema(ds.schema, where="dataset")


def read_table(ds: pads.Dataset, columns: Sequence[str] | None = None,
               filter: Any = None) -> pa.Table:
    """Read columns (and rows matching ``filter``, a ``pyarrow.dataset`` expression) shard by
    shard, naming the shard if one fails."""
    parts = [_read_fragment(frag, ds, filter, columns)
             for frag in ds.get_fragments(filter=filter)]
    if not parts:
        return ds.schema.empty_table().select(list(columns) if columns else ds.schema.names)
    return pa.concat_tables(parts)


def _read_fragment(frag, ds: pads.Dataset, filter: Any = None,
                   columns: Sequence[str] | None = None, count: bool = False):
    """One shard's rows matching ``filter`` (or, with ``count``, their number), naming the
    shard if it fails to read."""
    try:
        if count:
            return frag.count_rows(filter=filter)
        return frag.to_table(columns=columns, filter=filter, schema=ds.schema)
    except (pa.ArrowException, OSError) as err:
        raise CorruptShardError(f"shard {frag.path} failed to read: {err}") from None


def read_labels(ds: pads.Dataset, filter: Any = None) -> pa.Table:
    """Every label column (no signal) of the rows matching ``filter``."""
    meta = dataset_meta(ds)
    return read_table(ds, [n for n in ds.schema.names if n not in meta["channels"]], filter)


def windows_array(table: pa.Table, channels: Sequence[str]) -> np.ndarray:
    """Signals of a table as float32 ``(n_rows, n_channels, window)``; one copy, no per-row work."""
    n = table.num_rows
    if n == 0:
        w = table.schema.field(channels[0]).type.list_size
        return np.empty((0, len(channels), w), np.float32)
    out = None
    for c, name in enumerate(channels):
        col = table.column(name).combine_chunks()
        w = col.type.list_size
        flat = col.values.to_numpy(zero_copy_only=True)  # the list's child buffer: no copy
        if out is None:
            out = np.empty((n, len(channels), w), np.float32)
        out[:, c, :] = flat[col.offset * w:(col.offset + n) * w].reshape(n, w)
    return out


def load_windows(path_or_ds: Any, channels: Sequence[str] | None = None, filter: Any = None
                 ) -> tuple[np.ndarray, pa.Table]:
    """``(signals (n, n_channels, window), labels table)`` of the rows matching ``filter``."""
    ds = open_dataset(path_or_ds) if isinstance(path_or_ds, str) else path_or_ds
    meta = dataset_meta(ds)
    channels = list(channels or meta["channels"])
    unknown = sorted(set(channels) - set(meta["channels"]))
    if unknown:
        raise UserError(f"channels {unknown} are not in this dataset; it has {meta['channels']}")
    names = [n for n in ds.schema.names if n not in meta["channels"]]
    # shard by shard into one preallocated array: the peak is the signals plus one shard,
    # not the whole table twice over
    frags = list(ds.get_fragments(filter=filter))
    counts = [_read_fragment(f, ds, filter, count=True) for f in frags]
    window = ds.schema.field(channels[0]).type.list_size
    out = np.empty((sum(counts), len(channels), window), np.float32)
    parts, at = [], 0
    for frag, n in zip(frags, counts):
        part = _read_fragment(frag, ds, filter)
        if part.num_rows != n:
            raise CorruptShardError(f"shard {frag.path} gave {part.num_rows} rows, having "
                                    f"counted {n}: it changed while read; read it again")
        out[at:at + n] = windows_array(part, channels)
        parts.append(part.select(names))
        at += n
    if not parts:
        return out, ds.schema.empty_table().select(names)
    return out, pa.concat_tables(parts)
