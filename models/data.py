"""A dataset as the models meet it: read once per process, scaled as the run asks, and the
hashes that say which data a result was trained or scored on.

The harness (``benchmark``), the scoring of outside predictions (``score``) and the saved
models (``persist``) all read datasets through here, so the arrows go one way: each of them
imports this module, and this module imports none of them.
"""

from __future__ import annotations

import dataclasses
import hashlib
import time
from functools import lru_cache

import numpy as np

from brsbench.config import BenchConfig
from brsbench.datasets import dataset_meta, load_windows
from brsbench.datasets.read import content_hash, open_verified  # noqa: F401 (models' name)
from brsbench.errors import UserError

from .sim2real import normalize_by_recording


#: seconds this process spent reading datasets (``load``) that no run's timing has claimed
_UNCLAIMED_LOAD_SECONDS = [0.0]


@lru_cache(maxsize=4)
def load(data_dir: str):
    """``(windows, labels, metadata, manifest)`` of a dataset, read once per process, its
    shards verified against the manifest's sizes and sha256s (``brsbench.datasets.read``)."""
    t0 = time.perf_counter()
    ds, manifest = open_verified(data_dir)
    meta = dataset_meta(ds)
    x, labels = load_windows(ds)
    labels = {k: np.asarray(v) for k, v in labels.to_pydict().items()}
    _UNCLAIMED_LOAD_SECONDS[0] += time.perf_counter() - t0
    return x, labels, meta, manifest


def claim_load_seconds() -> float:
    """The reading time since the last claim (a run's ``timing.load_s``: the run that first
    needed a dataset in its process pays for reading it, whoever opened it)."""
    spent, _UNCLAIMED_LOAD_SECONDS[0] = _UNCLAIMED_LOAD_SECONDS[0], 0.0
    return spent


#: how the harness scales windows before any model sees them: ``none``, or ``recording``
#: (each window by the RMS of its recording: a simulation at one SNR, or a real file); the
#: schema's Choice, also for callers of ``run`` that do not pass through ``config.load``
NORMALIZE_CHOICE = next(f for f in dataclasses.fields(BenchConfig)
                  if f.name == "normalize").metadata["choice"]
NORMALIZE = tuple(v for v, _ in NORMALIZE_CHOICE.values)


def recording_groups(labels: dict) -> np.ndarray:
    """One id per row for its recording: the simulation and its SNR (each SNR's copy is a
    recording of its own), or the real file."""
    snr = np.nan_to_num(np.asarray(labels["snr_db"], dtype=np.float64), nan=-1e9, posinf=1e9)
    return np.stack([np.asarray(labels["sim_id"], dtype=np.float64), snr], axis=1)


@lru_cache(maxsize=4)
def inputs(data_dir: str, normalize: str = "none") -> np.ndarray:
    """The windows of a dataset as the models see them under ``normalize``."""
    x, labels, _, _ = load(data_dir)
    if normalize == "none":
        return x
    return normalize_by_recording(x, recording_groups(labels))


def dataset_info(data_dir: str) -> dict:
    """What a record says of the dataset it was trained or scored on."""
    _, _, _, man = load(data_dir)
    return {"path": data_dir, "name": man["name"], "dataset_hash": man["dataset_hash"],
            "content_hash": content_hash(man), "rows": man["rows"]}


def window_keys(labels) -> list[tuple[int, int, float]]:
    """Each row's key, ``(sim_id, window_index, snr_db)``: a window of a dataset. A real
    recording's SNR is unknown (NaN); every NaN is the one object ``math.nan`` here, so that
    two keys of one window compare and hash equal (NaN never equals NaN, but tuples and sets
    compare identical objects as equal) and the key's text stays ``nan``."""
    import math

    snr = [math.nan if v != v else v
           for v in np.asarray(labels["snr_db"], dtype=float).tolist()]
    return list(zip(np.asarray(labels["sim_id"]).astype(np.int64).tolist(),
                    np.asarray(labels["window_index"]).astype(np.int64).tolist(), snr))


def rows_hash(labels: dict) -> str:
    """The hash of a set of rows by their keys (``window_keys``): two results with one hash
    were scored on the same windows."""
    return hashlib.sha256(repr(sorted(window_keys(labels))).encode()).hexdigest()[:16]


def check_compatible(desc: dict, meta: dict, data_dir: str) -> None:
    """Refuse a dataset whose sample rate, window or channels the model was not trained on
    (``desc``: ``sample_rate_hz``, ``window``, ``channels``, as a saved model's ``model.json``
    or a training set's metadata give them)."""
    rate = float(meta["config"]["sample_rate_hz"])
    if abs(rate - desc["sample_rate_hz"]) > 1e-9 * rate:
        raise UserError(f"{data_dir} is sampled at {rate:g} Hz and the model was trained at "
                        f"{desc['sample_rate_hz']:g} Hz; import or generate the data at "
                        f"sample_rate_hz={desc['sample_rate_hz']:g}")
    if int(meta["window"]) != desc["window"]:
        raise UserError(f"{data_dir} has windows of {int(meta['window'])} samples and the "
                        f"model takes {desc['window']}; re-cut the data with "
                        f"window={desc['window']}")
    missing = [c for c in desc["channels"] if c not in meta["channels"]]
    if missing:
        raise UserError(f"{data_dir} has channels {meta['channels']}, and the model reads "
                        f"{desc['channels']}; record or import {missing} (a real sensor's "
                        "signal goes under the housing channel it stands for, e.g. "
                        "channel=acc_yh4)")
