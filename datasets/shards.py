"""Shard files on any filesystem ``pyarrow.fs`` opens: names, atomic writes, checksums, manifest.

Layout under the output directory (local path or URI)::

    data/part-00000-of-00016.parquet   the shards (Hugging Face naming)
    _shards/part-00000-of-00016.json   one record per finished shard: rows, bytes, sha256, hash
    manifest.json                      every shard's rows, bytes and sha256, once all are present
    README.md                          the dataset card

A shard is written under a hidden temporary name and moved into place when complete, after its
record: an interrupted run leaves no partial shard under a real name, and a rerun skips every
shard whose file matches its record's checksum. Readers ignore names that start with ``.``/``_``.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from typing import Any

import pyarrow.fs as pafs

from brsbench.errors import UserError
from brsbench.files import json_text, temp_name

DATA_DIR = "data"
RECORDS_DIR = "_shards"
MANIFEST = "manifest.json"
CARD = "README.md"
FORMAT = "brsbench-dataset"


@dataclass(frozen=True)
class Location:
    """A directory on a pyarrow filesystem."""

    fs: pafs.FileSystem
    root: str
    uri: str

    def path(self, *parts: str) -> str:
        return "/".join([self.root.rstrip("/"), *parts])


def locate(uri_or_path: str, key: str = "out_dir") -> Location:
    """A local path or any URI that ``pyarrow.fs.FileSystem.from_uri`` opens (``file://``,
    ``s3://``...); ``key`` names the setting it came from in the messages."""
    s = str(uri_or_path) if uri_or_path is not None else ""
    if not s or s == "???":
        raise UserError(f"{key} is not set; pass {key}=<path or URI>, e.g. {key}=data/tiny")
    if "://" in s:
        try:
            fs, root = pafs.FileSystem.from_uri(s)
        except Exception as err:  # pyarrow raises several types for unknown schemes
            raise UserError(f"{key}={s!r} cannot be opened by pyarrow.fs ({err}); use a local "
                            "path or a URI such as file:///abs/path or s3://bucket/prefix") from None
        return Location(fs, root, s)
    return Location(pafs.LocalFileSystem(), os.path.abspath(s), s)


def shard_name(index: int, count: int) -> str:
    return f"part-{index:05d}-of-{count:05d}.parquet"


def shard_path(loc: Location, index: int, count: int) -> str:
    return loc.path(DATA_DIR, shard_name(index, count))


def record_path(loc: Location, index: int, count: int) -> str:
    return loc.path(RECORDS_DIR, shard_name(index, count)[:-len(".parquet")] + ".json")


def exists(loc: Location, path: str) -> bool:
    return loc.fs.get_file_info(path).type == pafs.FileType.File


def size_of(loc: Location, path: str) -> int:
    return loc.fs.get_file_info(path).size


def sha256_of(loc: Location, path: str, chunk: int = 1 << 22) -> str:
    h = hashlib.sha256()
    with loc.fs.open_input_stream(path) as f:
        while True:
            block = f.read(chunk)
            if not block:
                break
            h.update(block)
    return h.hexdigest()


def write_bytes_atomic(loc: Location, path: str, data: bytes) -> None:
    loc.fs.create_dir(path.rsplit("/", 1)[0], recursive=True)
    tmp = temp_name(path)
    try:
        with loc.fs.open_output_stream(tmp) as f:
            f.write(data)
        loc.fs.move(tmp, path)
    except BaseException:
        if exists(loc, tmp):
            loc.fs.delete_file(tmp)
        raise


def write_json_atomic(loc: Location, path: str, obj: Any) -> None:
    """JSON in the project's layout (``brsbench.files.json_text``), atomically, on any fs."""
    write_bytes_atomic(loc, path, json_text(obj).encode())


def read_json(loc: Location, path: str) -> Any:
    with loc.fs.open_input_stream(path) as f:
        return json.loads(f.read().decode())


def list_files(loc: Location, sub: str) -> list[str]:
    sel = pafs.FileSelector(loc.path(sub), allow_not_found=True)
    return sorted(i.path for i in loc.fs.get_file_info(sel) if i.type == pafs.FileType.File)


def records(loc: Location) -> dict[str, dict]:
    """Every shard record present, by shard file name."""
    out = {}
    for p in list_files(loc, RECORDS_DIR):
        if p.endswith(".json") and not p.rsplit("/", 1)[1].startswith("."):
            rec = read_json(loc, p)
            out[rec["file"].rsplit("/", 1)[1]] = rec
    return out


#: A shard's temporary file not written to for this long (s) was left by an interrupted
#: writer; a live writer appends a row group every few seconds.
STALE_TEMP_S = 3600.0


def remove_temps(loc: Location, shard: str = "", older_than_s: float = 0.0) -> None:
    """Shard temporaries under ``data/``: those of the shard file named ``shard`` (every
    shard's when empty) not modified for ``older_than_s`` seconds.

    A shard's writer passes ``STALE_TEMP_S``: younger temporaries may belong to another job
    writing the same shard right now (a retry, a double submission) and are left to it. A
    completed dataset passes 0: no temporary is needed any more, and a job still writing a
    redundant copy finds its shard in place and skips it.
    """
    import time

    prefix = f".{shard}" + (".tmp-" if shard else "")
    sel = pafs.FileSelector(loc.path(DATA_DIR), allow_not_found=True)
    now = time.time()
    for info in loc.fs.get_file_info(sel):
        name = info.base_name
        if info.type != pafs.FileType.File or not name.startswith(prefix) or ".tmp-" not in name:
            continue
        mtime = info.mtime.timestamp() if info.mtime is not None else 0.0
        if now - mtime >= older_than_s:
            try:
                loc.fs.delete_file(info.path)
            except FileNotFoundError:  # removed in between by another job
                pass


def verify_record(loc: Location, rec: dict, checksum: bool = True) -> bool:
    """Does the shard file match its record (size, and sha256 when ``checksum``)?"""
    path = loc.path(rec["file"])
    if not exists(loc, path) or size_of(loc, path) != rec["bytes"]:
        return False
    return not checksum or sha256_of(loc, path) == rec["sha256"]
