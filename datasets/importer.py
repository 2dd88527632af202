"""Real recordings as a dataset: the shard layout, manifest, card and schema of a generated one.

``import_recordings(cfg)`` (``brsbench-import``) reads each recording, resamples it to the
dataset's rate through the simulator's anti-aliasing path (``brsbench.analysis.spectra.
resample``), cuts it into non-overlapping windows and writes them under the channel name a
simulation would use (``acc_yh4``, the drive-end housing's vertical acceleration, for the
CWRU drive-end sensor), in m/s^2, with the generated schema's labels. Each recording is one
group (``sim_id``), so no split cuts a recording. Four label columns are added: ``recording``
(its number), ``condition`` (healthy, ball, inner_race, outer_race), ``load_hp`` (-1 when
unknown) and ``source_file``. Labels a recording does not know (clearance, slip, SNR) are NaN.
The manifest lists the sha256 of every source file; the dataset hash is taken of them and of
the import's settings.

Everything is checked before the first shard is written: a missing file, an unknown variable,
a rate that cannot be resampled, a recording shorter than a window, or a non-finite sample is
refused with the file named.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

import brsbench
from brsbench.analysis.spectra import resample
from brsbench.config import SPEED_RANGE, ImportConfig, Range, load
from brsbench.errors import DatasetExistsError, invalid
from brsbench.files import json_text, temp_name
from brsbench.generator import characteristic_frequencies, get_bearing

from . import cwru
from . import shards as S
from .schema import LABELS, SCHEMA_VERSION, build_schema, class_names

CONDITIONS = ("healthy", "ball", "inner_race", "outer_race")
#: the conditions of the ball tasks (detect and size a ball defect); race faults are kept out
BALL_CONDITIONS = ("healthy", "ball")
#: the label columns an imported dataset adds, with their types
EXTRA = [("recording", "int32"), ("condition", "string"), ("load_hp", "int32"),
         ("source_file", "string")]
_FORMATS = (".mat", ".npz", ".csv", ".parquet")


@dataclass(frozen=True)
class Source:
    """One recording to import."""

    recording: int
    path: str
    variable: str
    sample_rate_hz: float
    rpm: float
    bearing: str
    condition: str
    defect_mm: float
    load_hp: int = -1
    scale: float = 1.0  # to m/s^2
    front_bearing: str = ""  # the other bearing, where known


@dataclass
class ImportReport:
    out_dir: str
    dataset_hash: str
    rows: int
    recordings: int
    windows: dict  # recording -> windows


def to_import_config(config: Any = None, **overrides: Any) -> ImportConfig:
    return load(ImportConfig, config, overrides)


def cwru_sources(cfg: ImportConfig) -> list[Source]:
    """The CWRU recordings ``cfg.recordings`` (all of the table when empty), labelled by the
    package's table."""
    numbers = list(cfg.recordings) or list(cwru.RECORDINGS)
    if cfg.sensor not in ("DE", "FE", "BA"):
        raise invalid("sensor", cfg.sensor, "DE, FE or BA", "DE is the drive-end accelerometer, "
                      "at the bearing with the seeded defect")
    out = []
    for i, n in enumerate(numbers):
        if n not in cwru.RECORDINGS:
            raise invalid(f"recordings[{i}]", n, f"a CWRU file number of the table "
                          f"({sorted(cwru.RECORDINGS)})", "see brsbench.datasets.cwru")
        out.append(cwru_source(n, cfg.src_dir, cfg.sensor))
    return out


def cwru_source(number: int, src_dir: str, sensor: str = "DE") -> Source:
    """CWRU recording ``number`` under ``src_dir`` as the package's table labels it; the
    variable of the ``sensor`` accelerometer, read in m/s^2."""
    r = cwru.RECORDINGS[number]
    return Source(recording=number, path=os.path.join(src_dir, r.path),
                  variable=f"{r.prefix}_{sensor}_time", sample_rate_hz=r.sample_rate_hz,
                  rpm=r.rpm, bearing=cwru.DRIVE_END, condition=r.condition,
                  defect_mm=r.defect_mm, load_hp=r.load_hp, scale=cwru.G,
                  front_bearing=cwru.FAN_END)


_TABLE_COLUMNS = ("path", "variable", "sample_rate_hz", "rpm", "bearing", "condition",
                  "defect_mm")


def table_sources(cfg: ImportConfig) -> list[Source]:
    """The recordings of a ``source=files`` table (CSV; see ImportConfig)."""
    if not cfg.table:
        raise invalid("table", cfg.table, "the path of a CSV table of recordings",
                      f"pass table=<file.csv> with the columns {list(_TABLE_COLUMNS)}")
    if not os.path.isfile(cfg.table):
        raise FileNotFoundError(f"table={cfg.table!r}: no such file; pass the CSV table of "
                                "recordings")
    with open(cfg.table, newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise ValueError(f"{cfg.table}: the table lists no recording; add one row per file")
    missing = [c for c in _TABLE_COLUMNS if c not in rows[0]]
    if missing:
        raise ValueError(f"{cfg.table}: columns {missing} are missing; the table needs "
                         f"{list(_TABLE_COLUMNS)} (and optionally scale, recording)")
    out = []
    for i, row in enumerate(rows):
        where = f"{cfg.table} row {i + 1}"

        def num(key, default=None, rng=None):
            text = (row.get(key) or "").strip()
            if not text:
                if default is None:
                    raise ValueError(f"{where}: {key} is empty; give a number")
                return default
            return (rng or Range()).check(f"{where}: {key}", text)

        out.append(Source(
            recording=int(num("recording", i)), path=os.path.join(cfg.src_dir, row["path"]),
            variable=row["variable"].strip(),
            sample_rate_hz=num("sample_rate_hz", rng=Range(100.0, 1e7, unit="Hz")),
            rpm=num("rpm", rng=SPEED_RANGE), bearing=row["bearing"].strip(),
            condition=row["condition"].strip(),
            defect_mm=num("defect_mm", rng=Range(0.0, 200.0, unit="mm")),
            scale=num("scale", 1.0, Range(0.0, 1e9, lo_open=True))))
    return out


def read_signal(src: Source) -> np.ndarray:
    """The recording's samples in m/s^2 (float64), or an error naming the file."""
    path = src.path
    ext = os.path.splitext(path)[1].lower()
    if ext not in _FORMATS:
        raise ValueError(f"{path}: unknown format {ext!r}; give a {', '.join(_FORMATS)} file")
    if not os.path.isfile(path):
        raise FileNotFoundError(f"{path}: no such file (recording {src.recording}); check "
                                "src_dir and the table's path")
    if ext == ".mat":
        from scipy.io import loadmat

        data = loadmat(path)
        keys = [k for k in data if not k.startswith("__")]
    elif ext == ".npz":
        data = np.load(path, allow_pickle=False)
        keys = list(data.files)
    elif ext == ".csv":
        import pyarrow.csv as pacsv

        data = pacsv.read_csv(path)
        keys = data.column_names
    else:
        data = pq.read_table(path)
        keys = data.column_names
    if src.variable not in keys:
        raise ValueError(f"{path}: no variable {src.variable!r} (it has {sorted(keys)}); name "
                         "one of them")
    raw = data[src.variable]
    if isinstance(raw, (pa.ChunkedArray, pa.Array)):
        raw = raw.to_numpy(zero_copy_only=False)
    x = np.asarray(raw, dtype=np.float64).ravel() * src.scale
    if not np.isfinite(x).all():
        raise ValueError(f"{path}: {src.variable} has non-finite samples "
                         f"({int((~np.isfinite(x)).sum())} of {x.size}); the file is damaged")
    return x


def _check(cfg: ImportConfig, sources: list[Source]) -> None:
    ids = [s.recording for s in sources]
    if len(set(ids)) != len(ids):
        raise ValueError(f"recording ids repeat: {sorted(ids)}; give each recording its own")
    for s in sources:
        where = f"recording {s.recording} ({s.path})"
        if s.condition not in CONDITIONS:
            raise ValueError(f"{where}: condition {s.condition!r} is not one of "
                             f"{list(CONDITIONS)}; label it so")
        if (s.condition == "healthy") != (s.defect_mm == 0):
            raise ValueError(f"{where}: condition {s.condition} with defect_mm "
                             f"{s.defect_mm:g}; a healthy recording has defect_mm 0 and a "
                             "faulty one a width above 0")
        get_bearing(s.bearing, f"{where}: bearing")
        ratio = cfg.sample_rate_hz / s.sample_rate_hz
        if ratio > 1.0 + 1e-9:
            raise ValueError(f"{where}: sampled at {s.sample_rate_hz:g} Hz, below "
                             f"sample_rate_hz={cfg.sample_rate_hz:g}; import at "
                             f"sample_rate_hz<={s.sample_rate_hz:g} (upsampling adds no "
                             "information)")


def _rows(cfg: ImportConfig, ids: list[int], sources: list[Source], signals: list[np.ndarray],
          sizes: list[float]) -> list[pa.Array]:
    """The columns of the windows of ``sources`` (group ids ``ids``), in schema order."""
    w = cfg.window
    cols: dict[str, list] = {n: [] for n, _, _ in LABELS}
    extra: dict[str, list] = {n: [] for n, _ in EXTRA}
    chunks = []
    for sim_id, s, x in zip(ids, sources, signals):
        nw = x.size // w
        chunks.append(x[:nw * w].astype(np.float32))
        f = characteristic_frequencies(get_bearing(s.bearing), s.rpm)
        size_class = sizes.index(s.defect_mm) if s.condition in BALL_CONDITIONS else -1
        row = {"sim_id": sim_id, "seed": 0, "defect": s.condition != "healthy",
               "defect_mm": s.defect_mm, "size_class": size_class, "speed_rpm": s.rpm,
               "speed_actual_rpm": s.rpm, "slip_pct": math.nan, "clearance_um": math.nan,
               "snr_db": math.nan, "sample_rate_hz": cfg.sample_rate_hz,
               "front_bearing": s.front_bearing, "rear_bearing": s.bearing,
               "defect_bearing": "rear", "fs_hz": f["fs"], "fc_hz": f["fc"], "fb_hz": f["fb"],
               "bpfo_hz": f["bpfo"], "bpfi_hz": f["bpfi"]}
        for name, _, _ in LABELS:
            cols[name] += list(range(nw)) if name == "window_index" else [row[name]] * nw
        for name, value in (("recording", s.recording), ("condition", s.condition),
                            ("load_hp", s.load_hp),
                            ("source_file", os.path.basename(s.path))):
            extra[name] += [value] * nw
    flat = np.concatenate(chunks)
    arrays = [pa.FixedSizeListArray.from_arrays(pa.array(flat), w)]
    arrays += [pa.array(cols[n], type=t) for n, t, _ in LABELS]
    arrays += [pa.array(extra[n], type={"int32": pa.int32(), "string": pa.string()}[t])
               for n, t in EXTRA]
    return arrays


def import_recordings(config: Any = None, *, command: str | None = None,
                      **overrides: Any) -> ImportReport:
    """Import real recordings as a dataset under ``out_dir``; see ImportConfig."""
    cfg = to_import_config(config, **overrides)
    for key in ("src_dir", "out_dir"):
        if getattr(cfg, key) in ("", "???"):
            raise invalid(key, getattr(cfg, key), "a path", f"pass {key}=<path>")
    if cfg.source == "cwru":
        sources = cwru_sources(cfg)
    elif cfg.source == "files":
        sources = table_sources(cfg)
    else:
        raise invalid("source", cfg.source, "'cwru' or 'files'",
                      "cwru imports the CWRU files; files imports the recordings of table=")
    _check(cfg, sources)
    signals, hashes = [], []
    for s in sources:
        x = read_signal(s)
        try:
            x = resample(x, s.sample_rate_hz, cfg.sample_rate_hz)
        except ValueError as err:
            raise ValueError(f"recording {s.recording} ({s.path}): {err}") from None
        if x.size < cfg.window:
            raise ValueError(f"recording {s.recording} ({s.path}): {x.size} samples at "
                             f"{cfg.sample_rate_hz:g} Hz hold no window of {cfg.window}; "
                             "shorten the window")
        signals.append(x)
        local = S.locate(os.path.dirname(os.path.abspath(s.path)))
        hashes.append({"file": os.path.relpath(s.path, cfg.src_dir),
                       "sha256": S.sha256_of(local, os.path.abspath(s.path)),
                       "bytes": os.path.getsize(s.path)})
    sizes = sorted({0.0} | {s.defect_mm for s in sources if s.condition == "ball"})
    content = {k: v for k, v in dataclasses.asdict(cfg).items()
               if k not in ("src_dir", "out_dir", "overwrite", "progress", "table")}
    content["sources"] = hashes
    h = hashlib.sha256(json_text(content).encode()).hexdigest()[:16]
    name = cfg.name or ("cwru" if cfg.source == "cwru" else "recordings")
    meta = {"schema_version": SCHEMA_VERSION, "generator_version": brsbench.__version__,
            "name": name, "dataset_hash": h, "channels": [cfg.channel], "window": cfg.window,
            "class_names": class_names(sizes), "class_sizes_mm": sizes, "real": True,
            "source": cfg.source, "extra_labels": [list(e) for e in EXTRA],
            "config": {**content, "sample_rate_hz": cfg.sample_rate_hz,
                       "channels": [cfg.channel], "window": cfg.window}}
    schema = build_schema([cfg.channel], cfg.window, meta)
    loc = S.locate(cfg.out_dir)
    _check_target(loc, cfg, h)
    _write(loc, cfg, schema, sources, signals, sizes, h, meta, hashes, command)
    windows = {s.recording: x.size // cfg.window for s, x in zip(sources, signals)}
    return ImportReport(out_dir=loc.uri, dataset_hash=h, rows=sum(windows.values()),
                        recordings=len(sources), windows=windows)


def _check_target(loc: S.Location, cfg: ImportConfig, h: str) -> None:
    man = loc.path(S.MANIFEST)
    if S.exists(loc, man) and S.read_json(loc, man).get("dataset_hash") != h \
            and not cfg.overwrite:
        raise DatasetExistsError(f"out_dir={loc.uri!r} holds another dataset; pick another "
                                 "out_dir, or pass overwrite=true to replace it")


def _write(loc, cfg, schema, sources, signals, sizes, h, meta, hashes, command) -> None:
    """Shards (one group of whole recordings each), then the card, then the manifest."""
    man = loc.path(S.MANIFEST)
    if S.exists(loc, man):
        loc.fs.delete_file(man)  # the directory never reads as complete while rewritten
    for old in S.list_files(loc, S.DATA_DIR):
        loc.fs.delete_file(old)
    for old in S.list_files(loc, S.RECORDS_DIR):
        loc.fs.delete_file(old)
    count = min(cfg.shard_count, len(sources))
    shards = []
    for i in range(count):
        mine = list(range(i, len(sources), count))
        part = [sources[k] for k in mine]
        arrays = _rows(cfg, mine, part, [signals[k] for k in mine], sizes)
        table = pa.Table.from_arrays(arrays, schema=schema)
        final = S.shard_path(loc, i, count)
        tmp = temp_name(final)
        loc.fs.create_dir(loc.path(S.DATA_DIR), recursive=True)
        try:
            with loc.fs.open_output_stream(tmp) as out:
                pq.write_table(table, out, compression="zstd", write_page_checksum=True)
            rec = {"file": f"{S.DATA_DIR}/{S.shard_name(i, count)}", "index": i,
                   "n_shards": count, "rows": table.num_rows, "simulations": len(part),
                   "bytes": S.size_of(loc, tmp), "sha256": S.sha256_of(loc, tmp),
                   "dataset_hash": h}
            S.write_json_atomic(loc, S.record_path(loc, i, count), rec)
            loc.fs.move(tmp, final)
        except BaseException:
            if S.exists(loc, tmp):
                loc.fs.delete_file(tmp)
            raise
        shards.append(rec)
    manifest = {"format": S.FORMAT, "schema_version": SCHEMA_VERSION,
                "generator_version": brsbench.__version__, "name": meta["name"],
                "dataset_hash": h, "n_shards": count, "rows": sum(r["rows"] for r in shards),
                "simulations": len(sources),
                "shards": [{k: r[k] for k in ("file", "rows", "simulations", "bytes", "sha256")}
                           for r in shards],
                "sources": hashes, "real": True, "command": command, "config": meta["config"]}
    S.write_bytes_atomic(loc, loc.path(S.CARD), _card(manifest, sources, signals, cfg).encode())
    S.write_json_atomic(loc, man, manifest)


def _card(manifest: dict, sources: list[Source], signals: list[np.ndarray],
          cfg: ImportConfig) -> str:
    lines = [f"# brsbench dataset `{manifest['name']}` (real recordings)", "",
             f"{manifest['rows']} windows of {cfg.window} samples at {cfg.sample_rate_hz:g} Hz "
             f"from {len(sources)} recordings ({cfg.source}), stored as `{cfg.channel}` in "
             f"m/s^2; dataset hash `{manifest['dataset_hash']}`. Each recording is one "
             "`sim_id`: split by it, never by row.", "",
             "| recording | condition | defect_mm | load_hp | rpm | native Hz | windows | sha256 |",
             "|---|---|---|---|---|---|---|---|"]
    for s, x, src in zip(sources, signals, manifest["sources"]):
        lines.append(f"| {s.recording} | {s.condition} | {s.defect_mm:g} | "
                     f"{s.load_hp if s.load_hp >= 0 else '-'} | {s.rpm:g} | "
                     f"{s.sample_rate_hz:g} | {x.size // cfg.window} | `{src['sha256'][:16]}` |")
    lines += ["", "Labels a recording does not know (clearance_um, slip_pct, snr_db) are NaN; "
              "size_class is -1 for race faults, which the ball tasks leave out.", "",
              "```bash", manifest.get("command") or "brsbench.datasets.importer."
              "import_recordings(...)", "```", ""]
    return "\n".join(lines)
