"""Write a dataset: sweep -> simulations (in parallel) -> noise at every SNR -> windows -> shards.

``write_dataset(cfg)`` writes one shard (``shard.index``) or all of them. Each shard is one job
under a Hydra launcher; whichever job finds every shard present writes the manifest and the
card. Everything is validated before the first simulation.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np
import pyarrow as pa
import pyarrow.fs as pafs

import brsbench
from brsbench.config import OPTIONAL, GenerateConfig, RecordingConfig, SystemConfig, load
from brsbench.errors import DatasetExistsError, SimulationError, UserError  # noqa: F401
from brsbench.generator import get_bearing, resolve_config
from brsbench.generator.simulate import add_noise, prepare_batch, simulate_batch, unit_noise

from . import history
from . import shards as S
from . import writer
from .card import write_card
from .schema import (EXTRA_TYPES, LABEL_NAMES, LOCATION_COLUMN, SCHEMA_VERSION, build_schema,
                     class_names, label_row)
from .stats import STATS, summarize_shards
from .sweep import (SimPoint, build_points, label_column, randomize_ranges, randomized_case,
                    shard_points, snr_levels, swept_locations)
from .writer import (Rows, ShardFile, check_target, clear_other_layout, retire_manifest,
                     verified)

_DEFAULT = GenerateConfig()
#: keys that do not change a dataset's content (where and how it is written)
_RUN_KEYS = ("out_dir", "overwrite", "batch_size", "n_threads", "progress", "stats", "shard")


@dataclass
class WriteReport:
    out_dir: str
    dataset_hash: str
    written: list = field(default_factory=list)
    skipped: list = field(default_factory=list)
    complete: bool = False
    summary: str | None = None  # windows and simulations per class, once complete
    rows: int = 0
    seconds: float = 0.0
    simulate_seconds: float = 0.0


def to_generate_config(config: Any = None, **overrides: Any) -> GenerateConfig:
    """The normalised GenerateConfig of a config (dataclass, mapping, OmegaConf node) and
    overrides: every value of its declared type and range (``brsbench.config.load``)."""
    return load(GenerateConfig, config, overrides)


def optional_keys(schema: type = GenerateConfig, prefix: str = "") -> tuple[str, ...]:
    """The keys added after the first datasets were written, left out of the content while at
    their defaults so that an existing dataset keeps its hash (an option at its default changes
    no row): every field marked OPTIONAL, at any depth of the schema (``rotor.front_housing``)."""
    import typing

    hints = typing.get_type_hints(schema)
    out: list[str] = []
    for f in dataclasses.fields(schema):
        if f.metadata.get(OPTIONAL):
            out.append(prefix + f.name)
        if dataclasses.is_dataclass(hints[f.name]):  # (a key added later inside an optional
            out += optional_keys(hints[f.name], f"{prefix}{f.name}.")  # group, too)
    return tuple(out)


_OPTIONAL_KEYS = optional_keys()


def content_config(cfg: GenerateConfig) -> dict:
    """The config as it determines the rows: without where and how it is written."""
    d = dataclasses.asdict(cfg)
    for k in _RUN_KEYS:
        d.pop(k)
    default = dataclasses.asdict(_DEFAULT)
    drawn = {r["key"] for r in d.get("randomize") or []}
    if not d["measurement"]["background_rms"] and "measurement.background_rms" not in drawn:
        d["measurement"]["background_structure_share"] = 0.0  # no background: no row moves
    for key in _OPTIONAL_KEYS:
        *parents, name = key.split(".")
        mine, base = d, default
        for part in parents:
            mine, base = mine.get(part), base[part]
            if mine is None:  # the whole group is left out already
                break
        if mine is not None and mine[name] == base[name]:
            del mine[name]
    m = d.get("measurement") or {}
    if not m.get("tones_sidebands"):  # a ratio of no sideband changes no row
        m.pop("tones_sideband_ratio", None)
    drawn_mod = any(k.startswith("measurement.background_shaft_modulation") for k in drawn)
    if "background_shaft_modulation" in m and not drawn_mod and (
            not any(m["background_shaft_modulation"]) or cfg.background_dir is not None):
        # zeros modulate nothing; with background_dir the real windows carry the background
        # (history.linear_chain drops the simulated one): no row moves
        del m["background_shaft_modulation"]
    rotor = d.get("rotor") or {}
    if ("load_modulation" in rotor and not any(rotor["load_modulation"])
            and not any(k.startswith("rotor.load_modulation") for k in drawn)):
        del rotor["load_modulation"]  # zeros swing nothing: no row moves
    for entry in d.get("randomize") or []:  # a uniform draw alone, as before scale and
        if entry.get("scale") == "linear":  # group existed
            del entry["scale"]
        if entry.get("group") is None:
            entry.pop("group", None)
    return d


def dataset_hash(cfg: GenerateConfig, background: str | None = None) -> str:
    """The hash of the normalised config's content keys: ``[4000, 6000]`` and
    ``[4000.0, 6000.0]`` (or ``"4000"``) are one sweep, one hash. ``background``: the content
    hash of ``background_dir``'s dataset, whose windows are in every row."""
    content = content_config(cfg)
    if background is not None:
        content = {**content, "background_content_hash": background}
    blob = json.dumps(content, sort_keys=True, default=str).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def simulate_kwargs(cfg: GenerateConfig) -> dict:
    """The keywords of ``simulate_batch`` that every simulation of the dataset shares: every
    recording key and option group the dataset inherits from SimulateConfig's schemas, and no
    noise (added per SNR at write time)."""
    keys = dataclasses.fields(RecordingConfig) + dataclasses.fields(SystemConfig)
    out = {f.name: getattr(cfg, f.name) for f in keys}
    out["channels"] = list(cfg.channels)
    if cfg.background_dir is not None:  # the real windows carry the background and tones
        out["measurement"] = history.linear_chain(cfg.measurement)
    return {**out, "snr_db": math.inf}


def validate(config: Any = None, **overrides: Any
             ) -> tuple[GenerateConfig, list[SimPoint], list[float]]:
    """Everything a run needs, checked before any simulation: the normalised config, its
    points and its SNRs. Every key is typed and ranged by the schema; this adds what depends
    on several keys (and, with ``background_dir``, reads and checks the background)."""
    return _checked(config, **overrides)[:3]


def _checked(config: Any = None, **overrides: Any
             ) -> tuple[GenerateConfig, list[SimPoint], list[float], history.Background | None]:
    """``validate``'s checks, with the background they read (None without
    ``background_dir``), so that a run reads it once."""
    cfg = to_generate_config(config, **overrides)
    if cfg.out_dir in ("", "???"):
        raise UserError(f"out_dir must be a path or URI, got {cfg.out_dir!r}; pass "
                        "out_dir=<path or URI>, e.g. out_dir=data/tiny")
    if not cfg.name:
        raise UserError("name must be a non-empty string, got ''; name the dataset, e.g. "
                        "name=my_sweep")
    points = build_points(cfg)
    snrs = snr_levels(cfg)
    resolve_config(**simulate_kwargs(cfg), speed_rpm=points[0].speed_actual_rpm)
    n_samples = int(round(cfg.duration_s * cfg.sample_rate_hz))
    if cfg.window > n_samples:
        raise UserError(f"window must be an integer in [16, {n_samples}] (the samples of one "
                        f"record: duration_s x sample_rate_hz), got {cfg.window!r}; shorten "
                        "the window or lengthen duration_s")
    bg = None
    if cfg.background_dir is not None:
        history.check_config(cfg)
        bg = history.load_background(cfg)
    sh = cfg.shard
    if sh.index is not None and sh.index >= sh.count:
        raise UserError(f"shard.index must be in [0, {sh.count - 1}] or null (every shard), got "
                        f"{sh.index!r}; a multirun writes shard.index=range(0,{sh.count})")
    if sh.count > len(points):
        raise UserError(f"shard.count={sh.count} exceeds the {len(points)} simulations of the "
                        f"sweep: some shards would be empty; use shard.count<={len(points)}")
    return cfg, points, snrs, bg


def _case(cfg: GenerateConfig, p: SimPoint) -> dict:
    """The simulator's per-case keys of the sweep point ``p``, its drawn keys included."""
    return dict(speed_rpm=p.speed_actual_rpm, defect_mm=p.defect_mm,
                clearance_um=p.clearance_um, seed=p.seed, slip_pct=p.slip_pct, **p.case(),
                **randomized_case(cfg, p))


def check_cases(cfg: GenerateConfig, points: Sequence[SimPoint]) -> None:
    """Every point the run will simulate, validated by the simulator as the run would (a key
    drawn by ``randomize`` may break a rule of several keys that the first point's check did
    not meet), before anything is written or retired: a refusal names the point by its
    seed (``simulation[seed=1234].measurement.background_structure_share must be ...``).
    In chunks, so that a sweep of any size holds one chunk's prepared cases at a time."""
    kwargs = simulate_kwargs(cfg)
    for start in range(0, len(points), 1024):
        chunk = points[start:start + 1024]
        prepare_batch([_case(cfg, p) for p in chunk],
                      names=[f"simulation[seed={p.seed}]" for p in chunk], **kwargs)


def _metadata(cfg: GenerateConfig, h: str) -> dict:
    sizes = None if "defect_mm" in cfg.sweep.drawn else cfg.sweep.defect_mm
    return {"schema_version": SCHEMA_VERSION, "generator_version": brsbench.__version__,
            "name": cfg.name, "dataset_hash": h, "channels": list(cfg.channels),
            "window": cfg.window, "class_names": class_names(sizes),
            "class_sizes_mm": sorted(float(s) for s in sizes) if sizes else [],
            "realism": {"speed_fluctuation_pct": cfg.noise.speed_fluctuation_pct,
                        "slip_pct": cfg.noise.slip_pct,
                        "on": bool(cfg.noise.speed_fluctuation_pct or cfg.noise.slip_pct
                                   or cfg.randomize)},
            "randomized": [{"key": key, "column": label_column(key), "low": lo, "high": hi,
                            **({"scale": r.scale} if r.scale != "linear" else {}),
                            **({"group": r.group} if r.group is not None else {})}
                           for (key, lo, hi), r in zip(randomize_ranges(cfg), cfg.randomize)],
            "extra_labels": [[c, typ] for c, typ in extra_label_types(cfg)],
            "config": content_config(cfg)}


def _background_meta(bg: history.Background | None) -> dict:
    """What the metadata and the manifest say of a history-based dataset's background."""
    return {} if bg is None else {"background": bg.record()}


class _Rows(Rows):
    """The rows of one row group from many simulations: each written once per SNR."""

    def __init__(self, cfg: GenerateConfig, sizes: list[float] | None):
        super().__init__(cfg.channels, cfg.window,
                         [(n, EXTRA_TYPES[typ]) for n, typ in extra_label_types(cfg)])
        self.located = swept_locations(cfg)
        self.cfg, self.sizes = cfg, sizes
        r = cfg.rotor
        self.defective = get_bearing(r.front_bearing if r.defect_bearing == "front"
                                     else r.rear_bearing)
        self.names = (get_bearing(r.front_bearing).name, get_bearing(r.rear_bearing).name)

    def add_simulation(self, point: SimPoint, clean: np.ndarray, snrs: Sequence[float]) -> None:
        if not np.isfinite(clean).all():
            bad = [c for c, x in zip(self.cfg.channels, clean) if not np.isfinite(x).all()]
            raise SimulationError(
                f"simulation {point.sim_id} (seed={point.seed}, speed_rpm="
                f"{point.speed_actual_rpm:g}, defect_mm={point.defect_mm:g}, "
                f"defect_location={point.defect_location}, clearance_um="
                f"{point.clearance_um:g}) gave non-finite samples on {bad}; nothing of it was "
                "written. Check the rotor parameters, or try a smaller integrator.rtol")
        unit = unit_noise(clean.shape, point.seed)
        power = clean.var(axis=-1, keepdims=True, dtype=np.float64)
        for snr in snrs:
            sig = add_noise(clean, snr, point.seed, unit, power)
            self.add(self.labels(point, snr), list(sig))

    def labels(self, point: SimPoint, snr: float, **extra) -> dict:
        # the size task's classes are the ball's sizes: a race defect has no size class
        size_class = (self.sizes.index(point.defect_mm)
                      if self.sizes is not None and point.defect_location in ("none", "ball")
                      else -1)
        located = {LOCATION_COLUMN: point.defect_location} if self.located else {}
        return label_row(
            sim_id=point.sim_id, seed=point.seed, defect=point.defect_mm > 0,
            defect_mm=point.defect_mm, size_class=size_class, speed_rpm=point.speed_rpm,
            speed_actual_rpm=point.speed_actual_rpm, slip_pct=point.slip_pct,
            clearance_um=point.clearance_um, snr_db=snr,
            sample_rate_hz=self.cfg.sample_rate_hz, front_bearing=self.names[0],
            rear_bearing=self.names[1], defect_bearing=self.cfg.rotor.defect_bearing,
            defective=self.defective, **located,
            **{label_column(k): v for k, v in point.randomized}, **extra)

    def add_history(self, point: SimPoint, contribution: np.ndarray | None,
                    bg: history.Background) -> None:
        """A history-based simulation: real windows, plus the scaled contribution of its
        defect (``contribution``: the defective minus the healthy run; None when healthy)."""
        if contribution is not None and not np.isfinite(contribution).all():
            self.add_simulation(point, contribution, [])  # raises, naming the simulation
        cfg = self.cfg
        n_windows = int(round(cfg.duration_s * cfg.sample_rate_hz)) // cfg.window
        record, cols, s = history.compose(bg, point.seed, n_windows, cfg.window,
                                          cfg.background_severity, contribution)
        self.add(self.labels(point, math.inf, background_severity=s,
                             background_recording=-1, background_window=-1),
                 list(record), cols)


#: label columns worth a dictionary (few distinct strings)
_STRINGS = ["front_bearing", "rear_bearing", "defect_bearing"]


def randomized_labels(cfg: GenerateConfig) -> list[str]:
    """The label columns of the keys this dataset randomises, after the fixed labels."""
    return [label_column(r.key) for r in cfg.randomize]


def extra_label_types(cfg: GenerateConfig) -> list[tuple[str, str]]:
    """The label columns after the fixed ones, with their types' names (``EXTRA_TYPES``):
    ``defect_location`` (string) when the sweep places defects beyond the ball, then one
    float64 per randomised key."""
    located = [(LOCATION_COLUMN, "string")] if swept_locations(cfg) else []
    background = list(history.EXTRA) if cfg.background_dir is not None else []
    return located + [(c, "double") for c in randomized_labels(cfg)] + background


def _label_names(cfg: GenerateConfig) -> list[str]:
    return list(LABEL_NAMES) + [c for c, _ in extra_label_types(cfg)]


def _compression(cfg: GenerateConfig) -> dict:
    """zstd for the labels; none for the signals, whose float32 mantissas do not compress
    (zstd saved under 1 % of their size and cost a fifth of the simulation time)."""
    return {**{c: "none" for c in cfg.channels}, **{n: "zstd" for n in _label_names(cfg)}}


def _parquet(cfg: GenerateConfig) -> dict:
    """The Parquet options of a generated shard: dictionaries for the few distinct strings,
    statistics for the labels (filters), none for the signals."""
    strings = _STRINGS + ([LOCATION_COLUMN] if swept_locations(cfg) else [])
    return {"compression": _compression(cfg), "use_dictionary": strings,
            "write_statistics": _label_names(cfg)}


def _lower_priority() -> None:
    """Run the writer thread at the lowest priority (Linux: a thread's own nice value), so it
    takes the cores the simulation leaves idle instead of stalling its parallel batch."""
    try:
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), 19)
    except (AttributeError, OSError):  # not Linux, or not permitted: run at normal priority
        pass


def _verified(cfg: GenerateConfig, loc: S.Location, index: int, h: str) -> bool:
    """A shard already written by this config whose file matches its record's sha256
    (never, with overwrite=true: every shard is written again)."""
    return not cfg.overwrite and verified(loc, index, cfg.shard.count, h)


def _write_shards(cfg: GenerateConfig, loc: S.Location, indices: Sequence[int],
                  points: list[SimPoint], snrs: list[float], schema: pa.Schema, h: str,
                  report: WriteReport, bg: history.Background | None = None) -> None:
    """Simulate and write the shards ``indices`` (skipping verified ones).

    Noise, windows and the Parquet write of one batch run on a second thread while the next
    batch (of this shard or the next) simulates. That thread takes its tasks in order, so the
    bytes are those of a sequential run.
    """
    from tqdm.auto import tqdm

    todo = []
    for i in indices:
        if _verified(cfg, loc, i, h):
            report.skipped.append(i)
        else:
            todo.append(i)
    sizes = None if "defect_mm" in cfg.sweep.drawn else sorted(cfg.sweep.defect_mm)
    kwargs = simulate_kwargs(cfg)
    work = {i: shard_points(points, i, cfg.shard.count) for i in todo}
    bar = tqdm(total=sum(len(w) for w in work.values()), unit="sim", leave=False,
               desc=f"{len(todo)} shard(s) of {cfg.shard.count}", disable=not cfg.progress)

    def write_group(shard: ShardFile, batch, sims) -> None:
        group = _Rows(cfg, sizes)
        for p, sim in zip(batch, sims):
            if bg is None:
                group.add_simulation(p, sim.signals, snrs)
            else:
                group.add_history(p, sim, bg)
        shard.write(group.table(schema), len(batch))
        bar.update(len(batch))

    def finish(shard: ShardFile) -> None:
        if shard.commit(skip_verified=not cfg.overwrite):
            report.written.append(shard.index)
            report.rows += shard.rows
        else:
            report.skipped.append(shard.index)

    failed: list[BaseException] = []

    def guarded(fn, *args) -> None:
        """Once a task has failed, the later ones (a shard's finish above all) do nothing."""
        if failed:
            return
        try:
            fn(*args)
        except BaseException as err:
            failed.append(err)
            raise

    pool = ThreadPoolExecutor(max_workers=1, initializer=_lower_priority)
    pending, open_files = None, []
    try:
        for i in todo:
            shard = ShardFile(loc, i, cfg.shard.count, schema, h, _parquet(cfg))
            open_files.append(shard)
            mine = work[i]
            for start in range(0, len(mine), cfg.batch_size):
                batch = mine[start:start + cfg.batch_size]
                t0 = time.perf_counter()
                cases = [_case(cfg, p) for p in batch]
                if bg is None:
                    sims = simulate_batch(cases, n_threads=cfg.n_threads, **kwargs)
                else:
                    sims = _contributions(cases, cfg.n_threads, kwargs)
                report.simulate_seconds += time.perf_counter() - t0
                if pending is not None:
                    pending.result()  # at most one batch waits: memory stays bounded
                pending = pool.submit(guarded, write_group, shard, batch, sims)
            pool.submit(guarded, finish, shard)
        pool.shutdown(wait=True)
        if failed:
            raise failed[0]
        for shard in open_files:
            if shard.index not in report.written + report.skipped:
                raise RuntimeError(f"shard {shard.index} was not finished")
    except BaseException:
        failed.append(RuntimeError("interrupted"))  # stop the writer thread's queue
        pool.shutdown(wait=True, cancel_futures=True)
        for shard in open_files:
            if shard.index not in report.written + report.skipped:
                shard.discard()
        raise
    finally:
        bar.close()


def _contributions(cases: list[dict], n_threads: int | None, kwargs: dict) -> list:
    """Per case, the defect's contribution at the sensor: its run minus the same case
    healthy (the same seed, rotor, randomised keys, sensor path and chain), in float64; None
    for a healthy case (nothing to simulate: its rows are real windows)."""
    defective = [i for i, c in enumerate(cases) if c["defect_mm"] > 0]
    pairs = []
    for i in defective:
        healthy = {k: v for k, v in cases[i].items() if k != "defect_location"}
        pairs += [cases[i], {**healthy, "defect_mm": 0.0}]
    sims = simulate_batch(pairs, n_threads=n_threads, **kwargs) if pairs else []
    out: list = [None] * len(cases)
    for k, i in enumerate(defective):
        a, b = sims[2 * k].signals, sims[2 * k + 1].signals
        out[i] = a.astype(np.float64) - b.astype(np.float64)
    return out


def finalize(cfg: GenerateConfig, loc: S.Location, h: str, command: str | None,
             bg: history.Background | None = None) -> str | None:
    """Write the manifest and the card if every shard is present (returning the card's count
    table), and remove an overwritten layout's files; None while shards are missing."""
    count = cfg.shard.count
    recs = S.records(loc)
    mine = []
    for i in range(count):
        rec = recs.get(S.shard_name(i, count))
        if rec is None or rec.get("dataset_hash") != h or not S.verify_record(loc, rec, False):
            return None
        mine.append(rec)
    clear_other_layout(loc, [r["file"].rsplit("/", 1)[1] for r in mine])
    S.remove_temps(loc)
    manifest = writer.manifest(cfg.name, h, mine, command, content_config(cfg),
                               **_background_meta(bg))
    # the manifest marks the dataset complete, so it comes last: a run that fails before it
    # (in the statistics pass, say) leaves every shard verified and the rerun finishes it
    summary = None
    if cfg.stats:
        summary = summarize_shards(loc, manifest, n_threads=cfg.n_threads)
        S.write_json_atomic(loc, loc.path(STATS), summary)
    elif loc.fs.get_file_info(loc.path(STATS)).type != pafs.FileType.NotFound:
        loc.fs.delete_file(loc.path(STATS))  # an overwritten dataset's summary
    table = write_card(loc, manifest, summary)
    writer.write_manifest(loc, manifest)
    return table


def write_dataset(config: Any = None, *, command: str | None = None, **overrides: Any
                  ) -> WriteReport:
    """Generate a dataset (or its shard ``shard.index``) under ``out_dir``; see GenerateConfig."""
    t0 = time.perf_counter()
    cfg, points, snrs, bg = _checked(config, **overrides)
    loc = S.locate(cfg.out_dir)
    h = dataset_hash(cfg, bg.content_hash if bg else None)
    check_target(loc, h, cfg.overwrite, n_shards=cfg.shard.count)
    indices = range(cfg.shard.count) if cfg.shard.index is None else [cfg.shard.index]
    check_cases(cfg, [p for i in indices for p in shard_points(points, i, cfg.shard.count)])
    retire_manifest(loc, h)
    schema = build_schema(cfg.channels, cfg.window, {**_metadata(cfg, h), **_background_meta(bg)})
    report = WriteReport(out_dir=loc.uri, dataset_hash=h)
    _write_shards(cfg, loc, indices, points, snrs, schema, h, report, bg)
    report.summary = finalize(cfg, loc, h, command, bg)
    report.complete = report.summary is not None
    report.seconds = time.perf_counter() - t0
    return report
