"""Real recordings as a dataset: the shard layout, manifest, card and schema of a generated one.

``import_recordings(cfg)`` (``brsbench-import``) reads each recording, resamples it to the
dataset's rate through the simulator's anti-aliasing path (``brsbench.analysis.spectra.
resample``), cuts it into non-overlapping windows and writes them under the channel name a
simulation would use (``acc_yh4``, the drive-end housing's vertical acceleration, for the
CWRU drive-end sensor; ``acc_yh2``, the fan-end housing's, for the fan-end one), in m/s^2,
with the generated schema's labels. Each recording is one
group (``sim_id``), so no split cuts a recording. Four label columns are added: ``recording``
(its number), ``condition`` (healthy, ball, inner_race, outer_race, or ``unknown``: a
recording of the machine whose state is to be found, which no task scores and every model can
be applied to), ``load_hp`` (-1 when unknown) and ``source_file``. Labels a recording does not
know (clearance, slip, SNR; the width of an unknown one's defect) are NaN, and an unknown
recording's ``defect`` is null.
The manifest lists every source (its labels, its file and the file's sha256); the dataset
hash is taken of them and of the import's settings, so two imports that differ in any label
or setting differ in hash.

Everything is checked before anything under ``out_dir`` is touched: every label against its
column's type and range, the table's columns, each file (its format, the variable's type and
shape, every sample finite once scaled and stored as float32), a rate that cannot be
resampled, a recording shorter than a window, a file listed twice. The shards are then written
under hidden temporary names; only once all of them are complete is the directory's previous
dataset (there only with ``overwrite=true`` or the same hash) replaced. A refused or
interrupted import leaves the previous dataset as it was.
"""

from __future__ import annotations

import csv
import dataclasses
import difflib
import hashlib
import math
import os
import re
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyarrow.fs as pafs

import brsbench
from brsbench.analysis.spectra import resample
from brsbench.config import SPEED_RANGE, ImportConfig, Range, load
from brsbench.errors import UserError, invalid
from brsbench.files import json_text
from brsbench.generator import get_bearing
from brsbench.generator.simulate import channel_dof

from . import cwru
from .cwru import cwru_source  # noqa: F401 (the importer's name for it)
from . import shards as S
from . import writer
from .schema import SCHEMA_VERSION, build_schema, class_names, extra_labels, label_row
from .recording import Source, check_file, float32_checked, read_signal
from .card import skeleton
from .writer import Rows, ShardFile, check_target, commit_all

CONDITIONS = ("healthy", "ball", "inner_race", "outer_race", "unknown")
#: the condition of a recording whose state is not known (the one a user wants diagnosed): its
#: ``defect`` is null and its ``defect_mm`` NaN, and no task trains or scores on it
UNKNOWN = "unknown"
#: the conditions of the ball tasks (detect and size a ball defect); race faults are kept out
BALL_CONDITIONS = ("healthy", "ball")
#: the label columns an imported dataset adds, with their types
EXTRA = [("recording", "int32"), ("condition", "string"), ("load_hp", "int32"),
         ("source_file", "string")]

#: the range of each numeric label, as the table and the package's CWRU table must give it
RECORDING_RANGE = Range(0, 2**31 - 1, integer=True,
                        fix="give each recording a whole-number id from 0 to 2147483647 "
                            "(the recording column is int32)")
LOAD_RANGE = Range(-1, 10**5, integer=True, unit="hp",
                   fix="give the motor load in whole hp, or -1 when unknown")
RATE_RANGE = Range(100.0, 1e7, unit="Hz", fix="give the file's sampling rate in Hz")
DEFECT_RANGE = Range(0.0, 200.0, unit="mm", fix="give the defect width in mm (0 = healthy)")
SCALE_RANGE = Range(0.0, 1e9, lo_open=True,
                    fix="give the factor from the file's unit to m/s^2 (9.80665 for g)")


@dataclass
class ImportReport:
    out_dir: str
    dataset_hash: str
    rows: int
    recordings: int
    windows: dict  # recording -> windows


def to_import_config(config: Any = None, **overrides: Any) -> ImportConfig:
    return load(ImportConfig, config, overrides)


def _unset(value: Any) -> bool:
    return value is None or str(value).strip() in ("", "???")


#: the node of the housing each CWRU accelerometer sits on (conf/rotor/cwru.yaml)
_SENSOR_NODE = {"DE": "4", "FE": "2"}


def default_cwru_files(sensor: str) -> list[int]:
    """The CWRU files ``cwru_sensor=<sensor>`` imports when ``recordings`` is empty: DE the
    drive-end files and 97 (the import as it has always been); FE the fan-end ball files
    282-293 and 97; near every file of the table; BA those of DE that hold a base
    accelerometer."""
    table = cwru.RECORDINGS.values()
    if sensor == "near":
        return [r.number for r in table]
    if sensor == "FE":
        return [r.number for r in table if r.defect_end in ("FE", "")]
    return [r.number for r in table if r.defect_end in ("DE", "")
            and (sensor != "BA" or "BA" in r.sensors)]


def cwru_sources(cfg: ImportConfig) -> list[Source]:
    """The CWRU recordings ``cfg.recordings`` (the sensor's default files when empty,
    :func:`default_cwru_files`), labelled by the package's table. ``cwru_sensor=near`` reads
    each file at the accelerometer of its defect's end and the healthy 97 at both (recordings
    97 and 10097, one file: the manifest lists it twice, with one sha256)."""
    if _unset(cfg.src_dir):
        raise invalid("src_dir", cfg.src_dir, "the folder of the CWRU files",
                      "pass src_dir=<folder>, e.g. src_dir=../shared/data/cwru")
    sensor = cfg.cwru_sensor
    node = _SENSOR_NODE.get(sensor)
    if node is not None and cfg.channel[-1:] != node:
        other = "2" if node == "4" else "4"
        end = "drive-end" if sensor == "DE" else "fan-end"
        raise invalid("channel", cfg.channel,
                      f"a channel at node {node} with cwru_sensor={sensor} (the {end} "
                      f"accelerometer sits on the node-{node} housing, not node {other}'s)",
                      f"pass channel=acc_yh{node}")
    numbers = list(cfg.recordings) or default_cwru_files(sensor)
    out = []
    for i, n in enumerate(numbers):
        if n not in cwru.RECORDINGS:
            raise invalid(f"recordings[{i}]", n, f"a CWRU file number of the table "
                          f"({sorted(cwru.RECORDINGS)})", "see brsbench.datasets.cwru")
        r = cwru.RECORDINGS[n]
        reads = [r.own_end] if sensor == "near" else [sensor]
        if sensor == "near" and r.condition == "healthy":
            reads = ["DE", "FE"]
        for at in reads:
            if at not in r.sensors:
                raise invalid(f"recordings[{i}]", n,
                              f"a file holding the {at} accelerometer with cwru_sensor="
                              f"{sensor} (file {r.path} holds {', '.join(r.sensors)} only)",
                              f"drop {n} from recordings, or pick cwru_sensor="
                              f"{r.sensors[0]}")
            out.append(cwru.cwru_source(n, cfg.src_dir, at))
    return out


_TABLE_COLUMNS = ("path", "variable", "sample_rate_hz", "rpm", "bearing", "condition",
                  "defect_mm")
_OPTIONAL_COLUMNS = ("scale", "recording", "load_hp")


def _base_dir(cfg: ImportConfig) -> str:
    """Where a relative path of the table is taken from: ``src_dir`` when given, else the
    table's own folder."""
    if not _unset(cfg.src_dir):
        return cfg.src_dir
    return os.path.dirname(os.path.abspath(cfg.table))


def _read_table(table: str) -> tuple[list[str], list[dict]]:
    """The header and rows of a CSV table (UTF-8, with or without a byte-order mark)."""
    try:
        with open(table, newline="", encoding="utf-8-sig") as fh:
            reader = csv.reader(fh)
            lines = list(reader)
    except UnicodeDecodeError as err:
        raise UserError(f"{table}: not UTF-8 text (byte {err.object[err.start:err.start + 1]!r}"
                        f" at offset {err.start}); save the table as a UTF-8 CSV") from None
    except csv.Error as err:
        raise UserError(f"{table}: not a readable CSV table ({err}); save it as CSV with a "
                        "header row") from None
    lines = [ln for ln in lines if any(cell.strip() for cell in ln)]
    if not lines:
        raise UserError(f"{table}: the table is empty; give a header row "
                        f"{list(_TABLE_COLUMNS)} and one row per file")
    header = [h.strip() for h in lines[0]]
    repeated = sorted({h for h in header if header.count(h) > 1})
    if repeated:
        raise UserError(f"{table}: columns {repeated} appear more than once in the header; "
                        "give each column once")
    allowed = _TABLE_COLUMNS + _OPTIONAL_COLUMNS
    for h in header:
        if h not in allowed:
            close = difflib.get_close_matches(h.lower(), allowed, n=1, cutoff=0.6)
            hint = f"did you mean {close[0]!r}? " if close else ""
            if not close and any(d in h for d in ";\t|"):
                hint = ("the header reads as one column: the table is comma-separated (save "
                        "it as CSV with commas, not semicolons or tabs); ")
            raise UserError(f"{table}: unknown column {h!r}; {hint}the table's columns are "
                            f"{list(_TABLE_COLUMNS)} and optionally {list(_OPTIONAL_COLUMNS)}")
    missing = [c for c in _TABLE_COLUMNS if c not in header]
    if missing:
        raise UserError(f"{table}: columns {missing} are missing; the table needs "
                        f"{list(_TABLE_COLUMNS)} (and optionally {list(_OPTIONAL_COLUMNS)})")
    rows = []
    for i, cells in enumerate(lines[1:]):
        if len(cells) > len(header):
            raise UserError(f"{table} row {i + 1}: {len(cells)} fields, the header has "
                            f"{len(header)}; quote a value that holds a comma")
        rows.append({h: (cells[k] if k < len(cells) else "").strip()
                     for k, h in enumerate(header)})
    if not rows:
        raise UserError(f"{table}: the table lists no recording; add one row per file")
    return header, rows


def table_sources(cfg: ImportConfig) -> list[Source]:
    """The recordings of a ``source=files`` table (CSV; see ImportConfig)."""
    if _unset(cfg.table):
        raise invalid("table", cfg.table, "the path of a CSV table of recordings",
                      f"pass table=<file.csv> with the columns {list(_TABLE_COLUMNS)}")
    if not os.path.isfile(cfg.table):
        raise FileNotFoundError(f"table={cfg.table!r}: no such file; pass the CSV table of "
                                "recordings")
    _, rows = _read_table(cfg.table)
    base = _base_dir(cfg)
    out = []
    for i, row in enumerate(rows):
        # the data row counted from 1, and the recording it becomes (the table's recording
        # column, or the row counted from 0 without one) and its file, as the card lists them
        where = (f"{cfg.table} row {i + 1} (recording {row.get('recording') or i}, "
                 f"{row.get('path') or 'no path'})")

        def num(key, rng, default=None):
            text = row.get(key, "")
            if not text:
                if default is None:
                    zero = " (0 for a healthy recording)" if key == "defect_mm" else ""
                    raise UserError(f"{where}: {key} is empty; give {rng.describe()}{zero}")
                return default
            return rng.check(f"{where}: {key}", text)

        def text(key):
            value = row[key]
            if not value:
                raise UserError(f"{where}: {key} is empty; give the file's {key}")
            return value

        out.append(Source(
            recording=num("recording", RECORDING_RANGE, i),
            path=os.path.join(base, os.path.expanduser(text("path"))),
            variable=text("variable"),
            sample_rate_hz=num("sample_rate_hz", RATE_RANGE), rpm=num("rpm", SPEED_RANGE),
            bearing=text("bearing"), condition=text("condition"),
            defect_mm=_width(row, where, num), load_hp=num("load_hp", LOAD_RANGE, -1),
            scale=num("scale", SCALE_RANGE, 1.0)))
    return out


def _width(row: dict, where: str, num) -> float:
    """A table row's ``defect_mm``: NaN for a recording of unknown condition (left empty), a
    width in range for any other."""
    if row.get("condition") != UNKNOWN:
        return num("defect_mm", DEFECT_RANGE)
    if row.get("defect_mm", ""):
        raise UserError(f"{where}: condition unknown with defect_mm {row['defect_mm']}; leave "
                        "defect_mm empty for a recording whose state is not known, or give "
                        "its condition")
    return math.nan


# --------------------------------------------------------------------------- checks


def _check_settings(cfg: ImportConfig) -> None:
    # the signal's column: a simulator channel name, which no label column has
    channel_dof(cfg.channel, "channel")


def _check(cfg: ImportConfig, sources: list[Source]) -> None:
    """Every label of every source against its column's type and range, and what depends on
    several of them; nothing is read or written."""
    ids = [s.recording for s in sources]
    if len(set(ids)) != len(ids):
        rep = sorted({i for i in ids if ids.count(i) > 1})
        raise UserError(f"recording ids {rep} repeat; give each recording its own")
    for s in sources:
        where = f"recording {s.recording} ({s.path})"
        RECORDING_RANGE.check(f"{where}: recording", s.recording)
        LOAD_RANGE.check(f"{where}: load_hp", s.load_hp)
        RATE_RANGE.check(f"{where}: sample_rate_hz", s.sample_rate_hz)
        SPEED_RANGE.check(f"{where}: rpm", s.rpm)
        if s.condition == UNKNOWN:
            if not math.isnan(s.defect_mm):
                raise UserError(f"{where}: condition unknown with defect_mm "
                                f"{s.defect_mm:g}; an unknown recording's width is not known "
                                "(NaN), or give its condition")
        else:
            DEFECT_RANGE.check(f"{where}: defect_mm", s.defect_mm)
        SCALE_RANGE.check(f"{where}: scale", s.scale)
        if not s.variable:
            raise UserError(f"{where}: the variable is empty; name the file's variable")
        if s.condition not in CONDITIONS:
            raise UserError(f"{where}: condition {s.condition!r} is not one of "
                            f"{list(CONDITIONS)}; label it so")
        if s.condition != UNKNOWN and (s.condition == "healthy") != (s.defect_mm == 0):
            raise UserError(f"{where}: condition {s.condition} with defect_mm "
                            f"{s.defect_mm:g}; a healthy recording has defect_mm 0 and a "
                            "faulty one a width above 0")
        b = get_bearing(s.bearing, f"{where}: bearing")
        if s.defect_bearing not in ("front", "rear"):
            raise UserError(f"{where}: defect_bearing must be 'front' or 'rear', got "
                            f"{s.defect_bearing!r}; say where the defective bearing sits")
        for place in ("front", "rear"):
            name = getattr(s, f"{place}_bearing")
            if not name:
                continue
            other = get_bearing(name, f"{where}: {place}_bearing")
            if place == s.defect_bearing and other.name != b.name:
                raise UserError(f"{where}: {place}_bearing {other.name!r} is not the "
                                f"defective bearing {b.name!r}, which sits at the "
                                f"{place}; name one bearing there")
        if s.defect_mm >= b.ball_mm:  # False for an unknown recording's NaN
            raise UserError(f"{where}: defect_mm must be below the ball diameter of the "
                            f"{b.name} ({b.ball_mm:g} mm), got {s.defect_mm:g}; give the "
                            "width in mm (inches x 25.4), or name the recording's bearing")
        ratio = cfg.sample_rate_hz / s.sample_rate_hz
        if ratio > 1.0 + 1e-9:
            raise UserError(f"{where}: sampled at {s.sample_rate_hz:g} Hz, below "
                            f"sample_rate_hz={cfg.sample_rate_hz:g}; import at "
                            f"sample_rate_hz<={s.sample_rate_hz:g} (upsampling adds no "
                            "information)")


#: the labels one recording has, whichever of its variables is read
_RECORDING_LABELS = ("condition", "defect_mm", "rpm", "load_hp")


def _check_duplicates(sources: list[Source], hashes: list[dict]) -> None:
    """One file's variable on two rows would be one recording in two groups (a split could
    train and test on it); one file labelled twice in two ways is a contradiction."""
    seen: dict[str, tuple[Source, dict]] = {}
    for s, h in zip(sources, hashes):
        other = seen.get(h["sha256"])
        if other is None:
            seen[h["sha256"]] = (s, h)
            continue
        o = other[0]
        both = (f"recording {o.recording} ({o.path}) and recording {s.recording} ({s.path}) "
                f"are the same file (sha256 {h['sha256'][:16]})")
        if o.variable == s.variable:
            raise UserError(f"{both}, variable {s.variable!r}: one recording listed twice "
                            "would sit in two groups; list it once")
        for key in _RECORDING_LABELS:
            if not _same(getattr(o, key), getattr(s, key)):
                raise UserError(f"{both}, labelled {key}={getattr(o, key)!r} and "
                                f"{key}={getattr(s, key)!r}: one recording has one {key}; "
                                "fix the table")


def _same(a: Any, b: Any) -> bool:
    """Equal labels, NaN equal to NaN (two variables of one unknown recording)."""
    nan = isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b)
    return nan or a == b


# --------------------------------------------------------------------------- rows


def _labels(cfg: ImportConfig, sim_id: int, s: Source, sizes: list[float], file: str) -> dict:
    """The label row of a recording's windows (group id ``sim_id``): the labels it knows,
    NaN for those it does not (slip, clearance, SNR), and the import's columns (EXTRA).
    ``file``: its ``source_file`` label (``source_file_names``)."""
    b = get_bearing(s.bearing)
    names = {p: get_bearing(getattr(s, f"{p}_bearing")).name if getattr(s, f"{p}_bearing")
             else (b.name if p == s.defect_bearing else "") for p in ("front", "rear")}
    return label_row(
        sim_id=sim_id, seed=0, defect=None if s.condition == UNKNOWN else
        s.condition != "healthy", defect_mm=s.defect_mm,
        size_class=sizes.index(s.defect_mm) if s.condition in BALL_CONDITIONS else -1,
        speed_rpm=s.rpm, speed_actual_rpm=s.rpm, slip_pct=math.nan, clearance_um=math.nan,
        snr_db=math.nan, sample_rate_hz=cfg.sample_rate_hz,
        front_bearing=names["front"], rear_bearing=names["rear"],
        defect_bearing=s.defect_bearing, defective=b, recording=s.recording,
        condition=s.condition, load_hp=s.load_hp, source_file=file)


#: keys that do not change a dataset's content (where and how it is written)
_RUN_KEYS = ("src_dir", "out_dir", "overwrite", "progress", "table")


#: Source fields added after the first imports, with the value they had implicitly before
_LATER_FIELDS = {"defect_bearing": "rear", "rear_bearing": ""}


def _source_record(s: Source, base: str, sha256: str, size: int) -> dict:
    """A source as the manifest lists it and the hash covers it: every field of the Source
    (the path relative to the base folder, so the hash does not depend on where the files
    lie), the bearing's geometry, and the file's sha256 and size."""
    rec = dataclasses.asdict(s)
    # fields added after imports were published enter only when set, so those keep their hash
    for key, default in _LATER_FIELDS.items():
        if rec[key] == default:
            del rec[key]
    if math.isnan(rec["defect_mm"]):  # an unknown recording's width: null in the JSON
        rec["defect_mm"] = None
    rec["file"] = os.path.relpath(rec.pop("path"), base)
    rec["bearing_geometry"] = dataclasses.asdict(get_bearing(s.bearing))
    rec.update(sha256=sha256, bytes=size)
    return rec


def import_recordings(config: Any = None, *, command: str | None = None,
                      **overrides: Any) -> ImportReport:
    """Import real recordings as a dataset under ``out_dir``; see ImportConfig."""
    cfg = to_import_config(config, **overrides)
    if _unset(cfg.out_dir):
        raise invalid("out_dir", cfg.out_dir, "a path", "pass out_dir=<path>")
    _check_settings(cfg)
    if cfg.source == "cwru":  # the schema's Choice: cwru or files
        sources = cwru_sources(cfg)
        base = cfg.src_dir
    else:
        sources = table_sources(cfg)
        base = _base_dir(cfg)
    _check(cfg, sources)
    records = []
    for s in sources:
        check_file(s)
        local = S.locate(os.path.dirname(os.path.abspath(s.path)))
        records.append(_source_record(s, base, S.sha256_of(local, os.path.abspath(s.path)),
                                      os.path.getsize(s.path)))
    _check_duplicates(sources, records)
    signals = []
    for s in sources:
        x = read_signal(s)
        try:
            x = resample(x, s.sample_rate_hz, cfg.sample_rate_hz)
        except ValueError as err:
            raise UserError(f"recording {s.recording} ({s.path}): {err}") from None
        if x.size < cfg.window:
            raise UserError(f"recording {s.recording} ({s.path}): {x.size} samples at "
                            f"{cfg.sample_rate_hz:g} Hz hold no window of {cfg.window}; "
                            "shorten the window")
        signals.append(float32_checked(s.path, s.variable, x,
                                        f"after resampling to {cfg.sample_rate_hz:g} Hz"))
    sizes = sorted({0.0} | {s.defect_mm for s in sources if s.condition == "ball"})
    content = {k: v for k, v in dataclasses.asdict(cfg).items() if k not in _RUN_KEYS}
    content["sources"] = records
    names = source_file_names(records)
    if any("/" in n for n in names):  # files told apart by their folders: labels, so the hash
        content["source_file"] = "path where two files share a name"
    h = hashlib.sha256(json_text(content).encode()).hexdigest()[:16]
    name = cfg.name or ("cwru" if cfg.source == "cwru" else "recordings")
    meta = {"schema_version": SCHEMA_VERSION, "generator_version": brsbench.__version__,
            "name": name, "dataset_hash": h, "channels": [cfg.channel], "window": cfg.window,
            "class_names": class_names(sizes), "class_sizes_mm": sizes, "real": True,
            "source": cfg.source, "extra_labels": [list(e) for e in EXTRA],
            # a recording of unknown condition has a null defect (an import without one keeps
            # the required column, and its bytes)
            **({"nullable_labels": ["defect"]} if any(s.condition == UNKNOWN for s in sources)
               else {}),
            "config": {**content, "sample_rate_hz": cfg.sample_rate_hz,
                       "channels": [cfg.channel], "window": cfg.window}}
    schema = build_schema([cfg.channel], cfg.window, meta)
    loc = S.locate(cfg.out_dir)
    check_target(loc, h, cfg.overwrite, what="this import")
    _write(loc, cfg, schema, sources, signals, sizes, h, meta, records, names, command)
    windows = {s.recording: x.size // cfg.window for s, x in zip(sources, signals)}
    return ImportReport(out_dir=loc.uri, dataset_hash=h, rows=sum(windows.values()),
                        recordings=len(sources), windows=windows)


def source_file_names(records: list[dict]) -> list[str]:
    """Each source's ``source_file`` label: its file's name, or, where two files of the
    import share a name in different folders (``2026-01/rec.mat``, ``2026-02/rec.mat``), its
    path relative to the base folder (``/``-separated; one file reached by two paths, by its
    sha256, takes the first), so that one label is one file (the splits group a file's
    readings by it). An import whose file names are unique keeps the labels, bytes and hash it
    had before paths were used."""
    files = [os.path.normpath(r["file"]).replace(os.sep, "/") for r in records]
    first: dict[str, str] = {}  # a file's bytes (sha256) -> the first path that reads them
    shas: dict[str, set] = {}  # a name -> the distinct files of that name
    for f, r in zip(files, records):
        first.setdefault(r["sha256"], f)
        shas.setdefault(os.path.basename(f), set()).add(r["sha256"])
    return [first[r["sha256"]] if len(shas[os.path.basename(f)]) > 1 else os.path.basename(f)
            for f, r in zip(files, records)]


def _write(loc, cfg, schema, sources, signals, sizes, h, meta, records, names,
           command) -> None:
    """Every shard (one group of whole recordings each) under a hidden temporary name first;
    only when all are complete is the previous dataset replaced (``writer.commit_all``), then
    the card and, last, the manifest. A failure before the replacement removes the
    temporaries and leaves ``out_dir`` as it was."""
    count = min(cfg.shard_count, len(sources))
    created = [p for p in (loc.root, loc.path(S.DATA_DIR))
               if loc.fs.get_file_info(p).type == pafs.FileType.NotFound]
    files: list[ShardFile] = []
    try:
        for i in range(count):
            mine = list(range(i, len(sources), count))
            rows = Rows([cfg.channel], cfg.window, extra_labels(meta))
            for k in mine:
                rows.add(_labels(cfg, k, sources[k], sizes, names[k]), [signals[k]])
            files.append(ShardFile(loc, i, count, schema, h, {"compression": "zstd"}))
            files[-1].write(rows.table(schema), len(mine))
            files[-1].close()
            del rows
    except BaseException:
        for f in files:
            f.discard()
        for d in reversed(created):  # the folders this run made, if nothing else is in them
            try:
                if not loc.fs.get_file_info(pafs.FileSelector(d, allow_not_found=True)):
                    loc.fs.delete_dir(d)
            except OSError:
                pass
        raise
    # everything is checked and written: replace the previous dataset
    try:
        commit_all(loc, files)
    except BaseException:
        for f in files:
            f.discard()
        raise
    manifest = writer.manifest(meta["name"], h, [f.record for f in files], command,
                               meta["config"], sources=records, real=True)
    S.write_bytes_atomic(loc, loc.path(S.CARD), _card(manifest, sources, signals, cfg).encode())
    writer.write_manifest(loc, manifest)


def _cell(name: str) -> str:
    """A file's name as a markdown table cell: in code, its pipes escaped (a table splits on
    them even in code), its line breaks written as ``\\n`` (a row is one line) and its
    backticks fenced by a longer run."""
    name = name.replace("\r", "\\r").replace("\n", "\\n")
    fence = "`" * (max((len(r) for r in re.findall(r"`+", name)), default=0) + 1)
    pad = " " if name.startswith("`") or name.endswith("`") else ""
    return f"{fence}{pad}{name.replace('|', chr(92) + '|')}{pad}{fence}"


def _card(manifest: dict, sources: list[Source], signals: list[np.ndarray],
          cfg: ImportConfig) -> str:
    """The card (``card.skeleton``): the recordings, each with its labels and its file's hash."""
    intro = [f"{manifest['rows']} windows of {cfg.window} samples at {cfg.sample_rate_hz:g} Hz "
             f"from {len(sources)} real recordings ({cfg.source}), stored as `{cfg.channel}` in "
             f"m/s^2; dataset hash `{manifest['dataset_hash']}`. Each recording is one "
             "`sim_id`: split by it, never by row."]
    table = ["", "## Recordings", "",
             "| recording | file | condition | defect_mm | load_hp | rpm | native Hz | windows "
             "| sha256 |",
             "|---|---|---|---|---|---|---|---|---|"]
    for s, x, src in zip(sources, signals, manifest["sources"]):
        width = "-" if math.isnan(s.defect_mm) else f"{s.defect_mm:g}"
        table.append(f"| {s.recording} | {_cell(src['file'])} | {s.condition} | {width} | "
                     f"{s.load_hp if s.load_hp >= 0 else '-'} | {s.rpm:g} | "
                     f"{s.sample_rate_hz:g} | {x.size // cfg.window} | `{src['sha256'][:16]}` |")
    table += ["", "Labels a recording does not know (clearance_um, slip_pct, snr_db) are NaN; "
              "size_class is -1 for race faults, which the ball tasks leave out."]
    if any(s.condition == UNKNOWN for s in sources):
        table += ["", "A recording of condition `unknown` is one whose state is to be found: "
                  "its `defect` is null and its `defect_mm` NaN; no task trains on it or "
                  "scores it, and `brsbench-predict` gives its classes."]
    meaning = {"recording": "the recording's id", "condition": f"one of {', '.join(CONDITIONS)}",
               "load_hp": "motor load, hp (-1: unknown)",
               "source_file": "the recording's file name (its path from the table's folder where "
                              "two files share a name)"}
    columns = [(cfg.channel, f"list<float32>[{cfg.window}]", "the recording's signal, m/s^2"),
               ("*", "", ""), *((n, t, meaning[n]) for n, t in EXTRA)]
    return skeleton(manifest, f"brsbench dataset `{manifest['name']}` (real recordings)",
                    ["vibration", "bearing", "fault-diagnosis", "real", "brsbench"],
                    intro, [], table, columns,
                    "brsbench.datasets.importer.import_recordings(...)")
