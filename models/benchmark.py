"""The benchmark harness: one (model, task, split, seed) -> one results JSON.

The model is a config node with ``_target_`` (``conf/model/*.yaml``): any scikit-learn-style
classifier, a pipeline over the 3D feature transformers, or a :class:`TorchClassifier`. The
harness loads the dataset once per process, splits it by simulation with the split's own
seed (every model and seed meets the same test simulations), trains on ``train`` (torch
models choose their epoch on ``val``), evaluates on ``test`` (or, for ``sim2real``, on a real
dataset, beside its controls) and writes ``<results_dir>/<task>/<split>/<model>/seed<k>.json``
atomically, with the per-window predictions, bootstrap intervals and the hashes that say which
data it was scored on.
"""

from __future__ import annotations

import dataclasses
import hashlib
import inspect
import json
import os
import subprocess
import time
import uuid
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
import sklearn
from sklearn.pipeline import Pipeline

import brsbench
from brsbench.config import BenchConfig
from brsbench.datasets import dataset_meta, load_windows
from brsbench.datasets.read import open_verified, read_manifest
from brsbench.datasets.splits import make_split
from brsbench.errors import UserError, invalid
from brsbench.files import atomic_path, write_json_atomic

from .classical import iter_estimators, needs_frequencies
from .features import Signal3D
from .persist import check_compatible, model_dir_of
from .persist import save_model as save_model_to
from .sim2real import (MARGIN, PLACEBO_FACTOR, control_features, fit_controls,
                       normalize_by_recording, per_recording, placebo_frequencies)
from .tasks import (BOOTSTRAP, balanced_accuracy, ball_rows, class_of, full_proba, targets,
                    test_metrics)


@lru_cache(maxsize=4)
def load(data_dir: str):
    """``(windows, labels, metadata, manifest)`` of a dataset, read once per process, its
    shards verified against the manifest's sizes and sha256s (``brsbench.datasets.read``)."""
    ds, manifest = open_verified(data_dir)
    meta = dataset_meta(ds)
    x, labels = load_windows(ds)
    labels = {k: np.asarray(v) for k, v in labels.to_pydict().items()}
    return x, labels, meta, manifest


#: how the harness scales windows before any model sees them: ``none``, or ``recording``
#: (each window by the RMS of its recording: a simulation at one SNR, or a real file); the
#: schema's Choice, also for callers of ``run`` that do not pass through ``config.load``
_NORMALIZE = next(f for f in dataclasses.fields(BenchConfig)
                  if f.name == "normalize").metadata["choice"]
NORMALIZE = tuple(v for v, _ in _NORMALIZE.values)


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


_FEATURES: dict = {}
#: bump when a feature transformer's output changes: the disk cache keys on it
FEATURES_VERSION = 1


def _features(data_dir: str, step, normalize: str = "none", cache_dir: str | None = None):
    """The stateless feature stage of a pipeline over every row, computed once per dataset
    content, stage parameters and normalisation: kept in memory for the process, and on disk
    under ``cache_dir`` (when given) for every later process, model, seed and split."""
    key = (data_dir, repr(step), normalize)
    if key not in _FEATURES:
        if len(_FEATURES) >= 8:
            _FEATURES.pop(next(iter(_FEATURES)))
        _FEATURES[key] = _cached_features(data_dir, step, normalize, cache_dir)
    return _FEATURES[key]


def feature_key(data_dir: str, step, normalize: str) -> str:
    """The disk cache's key: the dataset's content hash, the stage's parameters, the
    normalisation and the feature code's version."""
    _, _, _, manifest = load(data_dir)
    blob = json.dumps([content_hash(manifest), repr(step), normalize, FEATURES_VERSION,
                       brsbench.__version__])
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


def _cached_features(data_dir: str, step, normalize: str, cache_dir: str | None):
    if not cache_dir:
        return _compute_features(data_dir, step, normalize)
    path = os.path.join(cache_dir, feature_key(data_dir, step, normalize) + ".npz")
    if os.path.exists(path):
        cached = _read_cache(path, len(load(data_dir)[0]))
        if cached is not None:
            return cached
    feats, per_row = _compute_features(data_dir, step, normalize)
    os.makedirs(cache_dir, exist_ok=True)
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, features=feats, seconds_per_row=per_row)
    return feats, per_row


def _read_cache(path: str, rows: int) -> tuple[np.ndarray, float] | None:
    """A cached feature matrix of ``rows`` rows, or None when the file is damaged, truncated
    or of another shape (then it is computed again and replaced): a cache is never trusted
    over the data. Read without pickle, so a planted file cannot run code."""
    import warnings
    import zipfile

    try:
        with np.load(path, allow_pickle=False) as f:
            feats, per_row = f["features"], float(f["seconds_per_row"])
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as err:
        warnings.warn(f"feature cache {path} is unreadable ({err}); computing it again",
                      stacklevel=3)
        return None
    if feats.ndim != 2 or len(feats) != rows or not np.issubdtype(feats.dtype, np.floating):
        warnings.warn(f"feature cache {path} holds {feats.shape} {feats.dtype} features for "
                      f"{rows} rows; computing it again", stacklevel=3)
        return None
    return feats, per_row


def _compute_features(data_dir: str, step, normalize: str = "none") -> tuple[np.ndarray, float]:
    """(features of every row, seconds per row it took)."""
    x = inputs(data_dir, normalize)
    _, labels, _, _ = load(data_dir)
    cols = needs_frequencies(step)
    kw = {"freqs": np.stack([labels[c] for c in cols], axis=1)} if cols else {}
    t0 = time.perf_counter()
    with sklearn.config_context(enable_metadata_routing=True):
        feats = step.fit(x[:2], None, **{k: v[:2] for k, v in kw.items()}).transform(x, **kw)
    return feats, (time.perf_counter() - t0) / len(x)


def _stateless(step) -> bool:
    """A stage built only of the 3D feature transformers, which learn nothing but shapes:
    its output for a row depends on that row alone, so it can be computed once for all."""
    leaves = [e for e in iter_estimators(step) if not hasattr(e, "steps")
              and not hasattr(e, "transformer_list")]
    return bool(leaves) and all(isinstance(e, Signal3D) for e in leaves)


def git_commit() -> str | None:
    here = os.path.dirname(os.path.abspath(__file__))
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True,
                             text=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return out.stdout.strip() or None


#: Fitted attributes reported in the results when an estimator has them (the torch models').
_REPORTED = {"n_params": "n_params_", "epochs": "epochs_run_", "best_epoch": "best_epoch_",
             "validation_macro_f1": "val_macro_f1_",
             "train_windows_per_second": "train_windows_per_second_"}


def _params(estimator) -> dict:
    return estimator.get_params(deep=False) if hasattr(estimator, "get_params") else {}


def result_path(results_dir: str, task: str, split: str, model: str, seed: int) -> str:
    return os.path.join(results_dir, task, split, model, f"seed{seed}.json")


@dataclass
class TestSet:
    """The rows a model is scored on: windows, labels, targets, and where they come from."""

    x: np.ndarray
    labels: dict
    y: np.ndarray
    data_dir: str
    rows: np.ndarray  # of the test rows, in the dataset data_dir
    excluded: int = 0  # windows left out (race faults, sizes the training set lacks)


def test_part(sp, labels: dict) -> np.ndarray:
    """The rows a split tests on: its test part, less the windows the ball tasks leave out."""
    return sp.test[ball_rows(labels)[sp.test]]


def real_test_set(test_dir: str, task: str, meta: dict, normalize: str,
                  train: tuple[str, dict] | None = None) -> TestSet:
    """Every ball-task window of the dataset ``test_dir`` (a real one, by ``brsbench-import``),
    as a test set for a model trained on a dataset with metadata ``meta``: its rate, window
    and channels must match; for ``size``, its defect widths must be among the training
    classes (a window of another width is left out and counted). ``train``: the training
    dataset's ``(path, manifest)``, which may share no source file and no content with it."""
    xr, lr, meta_r, manifest_r = load(test_dir)
    check_real_test_set(test_dir, meta_r, manifest_r, train)
    check_compatible({"sample_rate_hz": float(meta["config"]["sample_rate_hz"]),
                      "window": int(meta["window"]), "channels": list(meta["channels"])},
                     meta_r, test_dir)
    if task == "size" and not meta.get("class_sizes_mm"):
        targets(task, lr, meta)  # raises the message for a training set without classes
    y = class_of(task, lr, meta.get("class_sizes_mm"))
    keep = y >= 0
    rows = np.flatnonzero(keep)
    channels = [list(meta_r["channels"]).index(c) for c in meta["channels"]]
    x = inputs(test_dir, normalize)[rows][:, channels]
    return TestSet(x=x, labels={k: v[rows] for k, v in lr.items()}, y=y[rows],
                   data_dir=test_dir, rows=rows, excluded=int(len(keep) - len(rows)))


def check_real_test_set(test_dir: str, meta_r: dict, manifest_r: dict,
                        train: tuple[str, dict] | None) -> None:
    """Refuse a sim-to-real test set that is not a real import, or that shares a source file
    (by sha256) or its content with the training dataset: a score on it would not measure
    the transfer to a machine the model never saw."""
    if not (meta_r.get("real") and manifest_r.get("real")):
        raise invalid("split.test_dir", test_dir, "a real dataset (made by brsbench-import)",
                      f"{test_dir} is synthetic ({manifest_r.get('name')!r}); import the "
                      "real recordings with brsbench-import and test on those")
    if train is None:
        return
    train_dir, manifest_t = train
    if content_hash(manifest_t) == content_hash(manifest_r):
        raise invalid("split.test_dir", test_dir, "a dataset other than the training set",
                      f"it holds the same shards as data_dir={train_dir}; test on real "
                      "recordings the model did not train on")
    shared = ({s["sha256"] for s in manifest_t.get("sources", [])}
              & {s["sha256"] for s in manifest_r.get("sources", [])})
    if shared:
        files = sorted(s["file"] for s in manifest_r["sources"] if s["sha256"] in shared)
        raise invalid("split.test_dir", test_dir, "recordings the training set does not hold",
                      f"{len(shared)} source file(s) are in both it and data_dir={train_dir} "
                      f"({files[:5]}); test on recordings kept out of training")


def _freqs_kw(cols, labels):
    return {"freqs": np.stack([labels[c] for c in cols], 1)} if cols else {}


def content_hash(manifest: dict) -> str:
    """The hash of a dataset's content: of its shards' sha256s, in order (the config hash
    says how it was made; this, what it holds)."""
    blob = "\n".join(sh["sha256"] for sh in manifest["shards"]).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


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


def machine() -> dict:
    """The CPU and the thread settings a result was computed with."""
    import platform

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next((ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name")),
                       cpu)
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version()}


def _torch_settings(estimator, n_threads: int | None) -> dict | None:
    """With torch loaded (a torch model, the project's or an outside one): fix its thread
    count, on which its results depend, and say so. None when torch is not in use."""
    import sys

    if "torch" not in sys.modules:
        return None
    import torch

    from .training import TorchClassifier

    if n_threads is not None:
        torch.set_num_threads(n_threads)
    return {"version": torch.__version__, "threads": torch.get_num_threads(),
            # TorchClassifier trains with torch.use_deterministic_algorithms(True)
            "deterministic_algorithms": isinstance(estimator, TorchClassifier),
            "device": getattr(estimator, "device", None)}


def save_predictions(path: str, labels: dict, y: np.ndarray, proba: np.ndarray,
                      class_names: list[str]) -> str:
    """Per-window predictions beside a result: keys, the true class, one probability per
    class (``brsbench-score`` reads the same layout)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    cols = {"sim_id": np.asarray(labels["sim_id"]),
            "window_index": np.asarray(labels["window_index"]),
            "snr_db": np.asarray(labels["snr_db"], dtype=np.float64), "y_true": y}
    if "recording" in labels:
        cols["recording"] = np.asarray(labels["recording"])
    cols.update({f"p_{n}": proba[:, i] for i, n in enumerate(class_names)})
    out = path[:-len(".json")] + ".predictions.parquet"
    with atomic_path(out) as tmp:
        pq.write_table(pa.table(cols), tmp)
    return out


def run(model_name: str, estimator: Any, *, data_dir: str, results_dir: str, task: str,
        split: str, seed: int, split_kwargs: dict | None = None, config: dict | None = None,
        progress: bool = False, normalize: str = "none", save_model: bool = False,
        split_seed: int = 0, n_threads: int | None = None,
        feature_cache: str | None = None, max_train_windows: int | None = None,
        max_val_windows: int | None = None) -> dict:
    """Train and evaluate one model; write and return its results record. An estimator whose
    ``fit`` names ``X_val`` and ``y_val`` gets the validation windows, one that names
    ``groups`` the simulation of each training row; one with a ``checkpoint_path`` parameter
    keeps its weights beside the record; one with a ``progress`` parameter shows its
    training progress when ``progress``.

    ``normalize='recording'`` scales every window by its recording's RMS first (every model).
    ``split='sim2real'`` trains and validates on ``data_dir`` and tests on every ball-task
    window of ``split_kwargs['test_dir']`` (a real dataset), with the controls and the
    per-recording figures of ``brsbench.models.sim2real``; a torch model with ``adabn=True``
    re-estimates its batch-norm statistics on those (unlabelled) windows first.
    ``save_model`` stores the fitted model beside the record (``brsbench.models.persist``).

    The split is drawn with ``split_seed`` (fixed by default), not the model's ``seed``: every
    model and seed is tested on the same simulations, whose keys' hash the record holds with
    the dataset's content hash, the CPU and (torch models) the thread count, fixed to
    ``n_threads`` when given. Per-window predictions are saved beside the record, and the
    metrics carry 95 % intervals from a bootstrap over the test simulations. A pipeline's
    stateless feature stage is computed once per dataset content and stage (on disk under
    ``feature_cache``, when given). ``max_train_windows`` trains on a random subset of the
    training windows (for a model too slow for them all), recorded as ``train_subsample``;
    ``max_val_windows`` does the same to the validation windows a model checks each epoch
    against (``val_subsample``); the test set is never subsampled.
    """
    _NORMALIZE.check("normalize", normalize)
    if task == "size" and split == "size_shift":
        raise UserError("split=size_shift is a detection split: its test defects are sizes "
                        "unseen in training, so a size classifier cannot name them; use "
                        "task=detect, or another split for task=size")
    x_raw, labels, meta, manifest = load(data_dir)
    kwargs = dict(split_kwargs or {})
    test_dir = kwargs.pop("test_dir", None)
    if split == "sim2real":
        if test_dir in (None, "", "???"):
            raise invalid("split.test_dir", test_dir, "the path of a real dataset",
                          "import one with brsbench-import and pass split.test_dir=<its "
                          "out_dir>")
        read_manifest(test_dir, "split.test_dir")  # an unset or unfinished one, by its key
    sp = make_split(labels, split, split_seed, **kwargs)
    y, class_names, sizes = targets(task, labels, meta)
    x = inputs(data_dir, normalize)
    # a model too slow for the whole training (or validation) set on the machine at hand: a
    # random subset of its windows (the run's seed), said in the record; the test set unchanged
    tr, subsampled = _subsample(sp.train, max_train_windows, [seed, 0x5AB])
    va, val_subsampled = _subsample(sp.val, max_val_windows, [seed, 0x5AC])
    if split == "sim2real":
        test = real_test_set(test_dir, task, meta, normalize, train=(data_dir, manifest))
    else:
        te = test_part(sp, labels)
        test = TestSet(x=x[te], labels={k: v[te] for k, v in labels.items()}, y=y[te],
                       data_dir=data_dir, rows=te, excluded=int(len(sp.test) - len(te)))
    for part, n in (("train", len(tr)), ("test", len(test.y))):
        if n == 0:
            raise UserError(f"split={split} leaves the {part} part empty on {data_dir}; use a "
                            "dataset with more simulations")
    path = result_path(results_dir, task, split, model_name, seed)
    torch_settings = _torch_settings(estimator, n_threads)
    params = _params(estimator)
    if "checkpoint_path" in params:
        estimator.set_params(checkpoint_path=path[:-len(".json")] + ".pt")
    if progress and "progress" in params:
        estimator.set_params(progress=True)
    cols = needs_frequencies(estimator)
    extra, placebo = {}, None
    fast = isinstance(estimator, Pipeline) and _stateless(estimator.steps[0][1])
    if fast:
        step = estimator.steps[0][1]
        feats, per_row = _features(data_dir, step, normalize, feature_cache)
        with sklearn.config_context(enable_metadata_routing=True):
            # the cache may hold another, equal stage's features: this one learns its shapes
            # too, so that the whole pipeline is fitted (to save, or to apply elsewhere)
            step.fit(x[:2], None, **_freqs_kw(cols, {k: v[:2] for k, v in labels.items()}))
        head = estimator[1:]
        f_test = (_features(test_dir, step, normalize, feature_cache)[0] if split == "sim2real"
                  else feats)[test.rows]
        t0 = time.perf_counter()
        with sklearn.config_context(enable_metadata_routing=True):
            head.fit(feats[tr], y[tr])
            train_s = time.perf_counter() - t0 + per_row * len(tr)
            t1 = time.perf_counter()
            proba = head.predict_proba(f_test)
            infer_s = time.perf_counter() - t1 + per_row * len(test.y)
            if split == "sim2real" and cols:
                placebo = head.predict_proba(step.transform(
                    test.x, **placebo_frequencies(_freqs_kw(cols, test.labels))))
        classes = head.classes_
        extra = {"feature_seconds_per_window": per_row,
                 "note": "features are computed once per process for all rows; train and "
                         "inference times add their measured cost per window"}
    else:
        fit_kw = _freqs_kw(cols, {k: v[tr] for k, v in labels.items()})
        fit_params = set(inspect.signature(estimator.fit).parameters)
        if {"X_val", "y_val"} <= fit_params:
            fit_kw.update(X_val=x[va], y_val=y[va])  # early stopping, checkpoint choice
        if "groups" in fit_params:  # the simulation of each row, for grouped CV inside fit
            fit_kw["groups"] = np.asarray(labels["sim_id"])[tr]
        speed = getattr(estimator, "speed_input", False)
        if speed:  # the shaft speed as an input of a torch model
            fit_kw.update(speed=labels["fs_hz"][tr], speed_val=labels["fs_hz"][va])
        test_kw = {"speed": test.labels["fs_hz"]} if speed else {}
        t0 = time.perf_counter()
        with sklearn.config_context(enable_metadata_routing=True):
            estimator.fit(x[tr], y[tr], **fit_kw)
            train_s = time.perf_counter() - t0
            saved = _save(estimator, path, model_name, task, class_names, meta, manifest,
                          normalize, cols) if save_model else None
            if split == "sim2real" and getattr(estimator, "adabn", False):
                estimator.adapt(test.x, **test_kw)  # batch-norm statistics of the real windows
            t1 = time.perf_counter()
            proba = estimator.predict_proba(test.x, **_freqs_kw(cols, test.labels), **test_kw)
            infer_s = time.perf_counter() - t1
            if split == "sim2real" and cols:
                placebo = estimator.predict_proba(
                    test.x, **placebo_frequencies(_freqs_kw(cols, test.labels)))
        classes = estimator.classes_
        extra = {key: getattr(estimator, attr) for key, attr in _REPORTED.items()
                 if hasattr(estimator, attr)}
    if fast and save_model:
        saved = _save(estimator, path, model_name, task, class_names, meta, manifest,
                      normalize, cols)
    metrics, full = test_metrics(task, test.y, proba, classes, len(class_names), sizes,
                                 test.labels)
    predictions = save_predictions(path, test.labels, test.y, full, class_names)
    record = {
        "model": model_name, "task": task, "split": split, "seed": seed,
        "metrics": metrics, "class_names": class_names, "normalize": normalize,
        "train_seconds": train_s, "inference_seconds": infer_s,
        "inference_windows_per_second": len(test.y) / max(infer_s, 1e-9),
        "n_train": int(len(tr)), "n_val": int(len(va)), "n_test": int(len(test.y)),
        "n_test_excluded": test.excluded, "held_out": sp.held_out, **extra,
        "train_subsample": subsampled, "val_subsample": val_subsampled,
        "split_seed": split_seed, "test_rows_hash": rows_hash(test.labels),
        "n_test_simulations": int(len(np.unique(test.labels["sim_id"]))),
        "bootstrap": dict(BOOTSTRAP), "predictions": os.path.basename(predictions),
        "dataset": dataset_info(data_dir),
        "machine": machine(), "torch": torch_settings,
        "git_commit": git_commit(), "brsbench_version": brsbench.__version__,
        "config": config,
    }
    if save_model:
        record.update(saved)  # the folder, and the run id its model.json holds
    if split == "sim2real":
        record["test_dataset"] = dataset_info(test_dir)
        record["sim2real"] = _sim2real_record(task, x[tr], y[tr], test, proba, placebo,
                                              classes, class_names, metrics)
    write_json_atomic(path, record)
    return record


def _subsample(ids: np.ndarray, limit: int | None, seed) -> tuple[np.ndarray, dict | None]:
    """``ids``, or a random ``limit`` of them (sorted) with ``{"of", "kept"}`` to record."""
    if limit is None or len(ids) <= limit:
        return ids, None
    keep = np.random.default_rng(seed).choice(len(ids), limit, replace=False)
    return np.sort(ids[keep]), {"of": int(len(ids)), "kept": int(limit)}


def dataset_info(data_dir: str) -> dict:
    """What a record says of the dataset it was trained or scored on."""
    _, _, _, man = load(data_dir)
    return {"path": data_dir, "name": man["name"], "dataset_hash": man["dataset_hash"],
            "content_hash": content_hash(man), "rows": man["rows"]}


def _sim2real_record(task, x_train, y_train, test: TestSet, proba, placebo, classes,
                     class_names, metrics) -> dict:
    """The controls, the placebo and the per-recording figures of a sim-to-real result."""
    from sklearn.metrics import roc_auc_score

    n = len(class_names)

    def scores(p, cls):
        full = full_proba(p, cls, n)
        pred = full.argmax(axis=1)
        out = {"balanced_accuracy": balanced_accuracy(test.y, pred)}
        if task == "detect" and len(np.unique(test.y)) == 2:
            out["auroc"] = float(roc_auc_score(test.y, full[:, 1]))
        return out, pred

    controls = {}
    fitted = fit_controls(x_train, y_train)
    feats = control_features(test.x)
    for name, rule in fitted.items():
        controls[name], _ = scores(rule.predict_proba(feats[name]), rule.classes_)
    if placebo is not None:
        controls["placebo"], _ = scores(placebo, classes)
    model, pred = scores(proba, classes)
    best = max(c["balanced_accuracy"] for c in controls.values())
    recording = np.asarray(test.labels.get("recording", test.labels["sim_id"]))
    return {"model": model, "controls": controls,
            "beats_controls": bool(model["balanced_accuracy"] > best + MARGIN),
            "margin": MARGIN, "placebo_factor": PLACEBO_FACTOR,
            "per_recording": per_recording(np.asarray(test.labels["sim_id"]), recording,
                                           test.y, pred, class_names)}


def _save(estimator, path, model_name, task, class_names, meta, manifest, normalize,
          cols) -> dict:
    """Save the fitted model beside the record: ``{"model_dir", "model_id"}`` for the record,
    the id also in the folder's model.json, so that the record and the folder are known to
    be of one run (a later run without save_model leaves an older folder in place)."""
    run_id = uuid.uuid4().hex
    info = {"model": model_name, "run_id": run_id, "task": task, "class_names": class_names,
            "sample_rate_hz": float(meta["config"]["sample_rate_hz"]),
            "window": int(meta["window"]), "channels": list(meta["channels"]),
            "normalize": normalize, "frequency_columns": list(cols),
            "class_sizes_mm": meta.get("class_sizes_mm") if task == "size" else None,
            "trained_on": {"name": manifest["name"], "dataset_hash": manifest["dataset_hash"]}}
    return {"model_dir": save_model_to(estimator, model_dir_of(path), info), "model_id": run_id}
