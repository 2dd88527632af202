"""The Arrow schema of a brsbench dataset: one row per window, labels beside the signals.

Signals are one fixed-size ``list<float32>`` column per channel, named by the channel
(``acc_y4``), so a reader can take a channel without the others and filter on labels without
reading any signal. The schema's metadata (key ``brsbench``) holds the schema version, the
generator version, the class names, the fully resolved config and its hash.
"""

from __future__ import annotations

import json
from typing import Any, Mapping, Sequence

import numpy as np
import pyarrow as pa

from brsbench.errors import UserError

SCHEMA_VERSION = "1.0"
META_KEY = b"brsbench"

#: label columns, in order, with their types and meaning (the README's schema table)
LABELS: tuple[tuple[str, pa.DataType, str], ...] = (
    ("sim_id", pa.int32(), "the clean simulation the window comes from: the group no split may cut"),
    ("window_index", pa.int32(), "place of the window in its record, from 0"),
    ("seed", pa.int64(), "the simulation's seed (start angles and measurement noise)"),
    ("defect", pa.bool_(), "true when the bearing has a defect (on a ball, or where defect_location says)"),
    ("defect_mm", pa.float64(), "defect width, mm (0 = healthy)"),
    ("size_class", pa.int16(), "index into the class names of the metadata (-1: sizes drawn from a range, or a race defect)"),
    ("speed_rpm", pa.float64(), "nominal shaft speed, rpm"),
    ("speed_actual_rpm", pa.float64(), "simulated speed (differs from nominal with noise.speed_fluctuation_pct)"),
    ("slip_pct", pa.float64(), "ball and cage slip of this simulation, percent (0 = pure rolling)"),
    ("clearance_um", pa.float64(), "radial internal clearance, um"),
    ("snr_db", pa.float64(), "measurement noise, dB (inf = none)"),
    ("sample_rate_hz", pa.float64(), "sampling rate, Hz"),
    ("front_bearing", pa.string(), "bearing at node 2"),
    ("rear_bearing", pa.string(), "bearing at node 4"),
    ("defect_bearing", pa.string(), "which bearing has the defective ball: front or rear"),
    ("fs_hz", pa.float64(), "shaft frequency at the nominal speed, Hz"),
    ("fc_hz", pa.float64(), "cage frequency of the defective bearing, Hz"),
    ("fb_hz", pa.float64(), "ball-defect frequency (2 x ball spin) of the defective bearing, Hz"),
    ("bpfo_hz", pa.float64(), "outer-race ball-pass frequency of the defective bearing, Hz"),
    ("bpfi_hz", pa.float64(), "inner-race ball-pass frequency of the defective bearing, Hz"),
)
LABEL_NAMES = tuple(name for name, _, _ in LABELS)


def label_row(*, sim_id: int, seed: int, defect: bool, defect_mm: float, size_class: int,
              speed_rpm: float, speed_actual_rpm: float, slip_pct: float, clearance_um: float,
              snr_db: float, sample_rate_hz: float, front_bearing: str, rear_bearing: str,
              defect_bearing: str, defective: Any, **extra: Any) -> dict:
    """The labels of a block of windows, every column of :data:`LABELS` but ``window_index``
    (numbered by the writer) and then ``extra``: one place for every producer, so a label
    added to LABELS is given by all of them or by none. ``defective``: the defective bearing
    (``brsbench.generator.get_bearing``), whose characteristic frequencies at ``speed_rpm``
    fill the ``*_hz`` columns."""
    # here, not at the top: a reader of datasets imports this module without the simulator
    from brsbench.generator import characteristic_frequencies

    f = characteristic_frequencies(defective, speed_rpm)
    row = {"sim_id": sim_id, "seed": seed, "defect": defect, "defect_mm": defect_mm,
           "size_class": size_class, "speed_rpm": speed_rpm,
           "speed_actual_rpm": speed_actual_rpm, "slip_pct": slip_pct,
           "clearance_um": clearance_um, "snr_db": snr_db, "sample_rate_hz": sample_rate_hz,
           "front_bearing": front_bearing, "rear_bearing": rear_bearing,
           "defect_bearing": defect_bearing, "fs_hz": f["fs"], "fc_hz": f["fc"],
           "fb_hz": f["fb"], "bpfo_hz": f["bpfo"], "bpfi_hz": f["bpfi"], **extra}
    return row


def class_names(defect_sizes_mm: Sequence[float] | None) -> list[str]:
    """Class names of the size task: ``healthy`` for 0, then ``0.15mm``... in ascending order."""
    if defect_sizes_mm is None:
        return []
    return ["healthy" if s == 0 else f"{s:g}mm" for s in sorted(defect_sizes_mm)]


#: the label column of a defect's location: ``none`` (healthy), ``ball``, ``inner`` or
#: ``outer``; written only by a dataset that sweeps locations beyond the ball
#: (``sweep.defect_location``), so every dataset made before it keeps its bytes
LOCATION_COLUMN = "defect_location"
#: every value of that column, a healthy row's first
LOCATIONS = ("none", "ball", "inner", "outer")
#: the location of an imported recording whose condition is ``unknown``: not a class of any
#: task, so every task leaves its rows out
UNKNOWN_LOCATION = "unknown"
#: an imported recording's ``condition`` as a location
CONDITION_LOCATIONS = {"healthy": "none", "ball": "ball", "inner_race": "inner",
                       "outer_race": "outer", "unknown": UNKNOWN_LOCATION}


def defect_locations(labels: Mapping[str, Any]) -> np.ndarray:
    """Where each row's defect is, one of :data:`LOCATIONS` (a string array), from whatever
    the dataset holds: its ``defect_location`` column; an imported dataset's ``condition``
    (``inner_race`` -> ``inner``...; ``unknown`` -> :data:`UNKNOWN_LOCATION`); else (every
    dataset written before the column, or sweeping the ball alone) ``ball`` where ``defect``
    is true and ``none`` where it is false.
    The one reading of a row's location, for every reader (tasks, statistics, card)."""
    if LOCATION_COLUMN in labels:
        return np.asarray(labels[LOCATION_COLUMN]).astype(str)
    if "condition" in labels:
        cond = np.asarray(labels["condition"]).astype(str)
        unknown = sorted(set(cond.tolist()) - set(CONDITION_LOCATIONS))
        if unknown:
            raise UserError(f"condition {unknown[0]!r} is not one of "
                            f"{sorted(CONDITION_LOCATIONS)}; re-import the recordings with "
                            "brsbench-import")
        return np.array([CONDITION_LOCATIONS[c] for c in cond.tolist()], dtype=str)
    return np.where(np.asarray(labels["defect"]).astype(bool), "ball", "none")


#: the types an extra label column may have, by the name the metadata gives them
EXTRA_TYPES = {"double": pa.float64(), "int32": pa.int32(), "string": pa.string()}


def extra_labels(meta: dict[str, Any]) -> list[tuple[str, pa.DataType]]:
    """A dataset's label columns beyond the fixed ones, in order, as the metadata's
    ``extra_labels`` lists them: the keys a generated dataset randomises (float64) or an
    imported dataset's recording columns."""
    return [(name, EXTRA_TYPES[typ]) for name, typ in meta.get("extra_labels", [])]


def build_schema(channels: Sequence[str], window: int, meta: dict[str, Any] | None = None
                 ) -> pa.Schema:
    """The schema: a signal column per channel, the fixed labels, then the extra labels the
    metadata lists (``extra_labels``). Every column is required, but the labels the metadata
    lists as ``nullable_labels`` (``defect``, in an import holding a recording of unknown
    condition; no other dataset has the key, so their schemas are as before)."""
    nullable = set((meta or {}).get("nullable_labels") or ())
    fields = [pa.field(c, pa.list_(pa.float32(), window), nullable=False) for c in channels]
    fields += [pa.field(name, typ, nullable=name in nullable) for name, typ, _ in LABELS]
    fields += [pa.field(name, typ, nullable=False) for name, typ in extra_labels(meta or {})]
    schema = pa.schema(fields)
    if meta is not None:
        schema = schema.with_metadata({META_KEY: json.dumps(meta, sort_keys=True).encode()})
    return schema


def schema_meta(schema: pa.Schema) -> dict[str, Any]:
    """The ``brsbench`` metadata of a schema; ValueError if it has none."""
    raw = (schema.metadata or {}).get(META_KEY)
    if raw is None:
        raise UserError("this Parquet data has no brsbench metadata: it was not written by "
                        "brsbench-generate (or its schema metadata was stripped)")
    return json.loads(raw)


def check_schema(schema: pa.Schema, where: str) -> dict[str, Any]:
    """Check a schema against the one its own metadata describes; return the metadata."""
    meta = schema_meta(schema)
    if meta.get("schema_version") != SCHEMA_VERSION:
        raise UserError(f"{where}: schema version {meta.get('schema_version')!r}, this brsbench "
                        f"reads {SCHEMA_VERSION!r}; regenerate the dataset or install the "
                        "brsbench version that wrote it")
    want = build_schema(meta["channels"], meta["window"], meta)
    for f in want:
        if f.name not in schema.names:
            raise UserError(f"{where}: column {f.name!r} is missing")
        got = schema.field(f.name).type
        if got != f.type:
            raise UserError(f"{where}: column {f.name!r} has type {got}, expected {f.type}")
    return meta
