"""The benchmark harness: one (model, task, split, seed) -> one results JSON.

The model is a config node with ``_target_`` (``conf/model/*.yaml``): any scikit-learn-style
classifier, a pipeline over the 3D feature transformers, or a :class:`TorchClassifier`. The
harness loads the dataset once per process, splits it by simulation, trains on ``train``
(torch models stop early on ``val``), evaluates on ``test`` and writes
``<results_dir>/<task>/<split>/<model>/seed<k>.json`` atomically.
"""

from __future__ import annotations

import inspect
import os
import subprocess
import time
from functools import lru_cache
from typing import Any

import numpy as np
import sklearn
from sklearn.pipeline import Pipeline

import brsbench
from brsbench.files import write_json_atomic
from brsbench.datasets import dataset_meta, load_windows, open_dataset
from brsbench.datasets.read import read_manifest
from brsbench.datasets.splits import make_split

from .classical import iter_estimators, needs_frequencies
from .features import Signal3D
from .tasks import evaluate, targets


@lru_cache(maxsize=2)
def load(data_dir: str):
    """``(windows, labels, metadata, manifest)`` of a dataset, read once per process."""
    ds = open_dataset(data_dir)
    meta = dataset_meta(ds)
    x, labels = load_windows(ds)
    labels = {k: np.asarray(v) for k, v in labels.to_pydict().items()}
    _, manifest = read_manifest(data_dir)
    return x, labels, meta, manifest


_FEATURES: dict = {}


def _features(data_dir: str, step):
    """The stateless feature stage of a pipeline over every row, computed once per process
    (keyed by the stage's parameters)."""
    key = (data_dir, repr(step))
    if key not in _FEATURES:
        if len(_FEATURES) >= 8:
            _FEATURES.pop(next(iter(_FEATURES)))
        _FEATURES[key] = _compute_features(data_dir, step)
    return _FEATURES[key]


def _compute_features(data_dir: str, step) -> tuple[np.ndarray, float]:
    """(features of every row, seconds per row it took)."""
    x, labels, _, _ = load(data_dir)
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
_REPORTED = {"n_params": "n_params_", "epochs": "epochs_run_",
             "train_windows_per_second": "train_windows_per_second_"}


def _params(estimator) -> dict:
    return estimator.get_params(deep=False) if hasattr(estimator, "get_params") else {}


def result_path(results_dir: str, task: str, split: str, model: str, seed: int) -> str:
    return os.path.join(results_dir, task, split, model, f"seed{seed}.json")


def run(model_name: str, estimator: Any, *, data_dir: str, results_dir: str, task: str,
        split: str, seed: int, split_kwargs: dict | None = None, config: dict | None = None,
        progress: bool = False) -> dict:
    """Train and evaluate one model; write and return its results record. An estimator with
    a ``checkpoint_path`` parameter keeps its weights beside the record; one with a
    ``progress`` parameter shows its training progress when ``progress``."""
    if task == "size" and split == "size_shift":
        raise ValueError("split=size_shift is a detection split: its test defects are sizes "
                         "unseen in training, so a size classifier cannot name them; use "
                         "task=detect, or another split for task=size")
    x, labels, meta, manifest = load(data_dir)
    sp = make_split(labels, split, seed, **(split_kwargs or {}))
    y, class_names, sizes = targets(task, labels, meta)
    for part in ("train", "test"):
        if len(sp.part(part)) == 0:
            raise ValueError(f"split={split} leaves the {part} part empty on {data_dir}; use a "
                             "dataset with more simulations")
    tr, va, te = sp.train, sp.val, sp.test
    path = result_path(results_dir, task, split, model_name, seed)
    params = _params(estimator)
    if "checkpoint_path" in params:
        estimator.set_params(checkpoint_path=path[:-len(".json")] + ".pt")
    if progress and "progress" in params:
        estimator.set_params(progress=True)
    extra = {}
    if isinstance(estimator, Pipeline) and _stateless(estimator.steps[0][1]):
        step = estimator.steps[0][1]
        feats, per_row = _features(data_dir, step)
        head = estimator[1:]
        t0 = time.perf_counter()
        with sklearn.config_context(enable_metadata_routing=True):
            head.fit(feats[tr], y[tr])
            train_s = time.perf_counter() - t0 + per_row * len(tr)
            t1 = time.perf_counter()
            proba = head.predict_proba(feats[te])
        infer_s = time.perf_counter() - t1 + per_row * len(te)
        classes = head.classes_
        extra = {"feature_seconds_per_window": per_row,
                 "note": "features are computed once per process for all rows; train and "
                         "inference times add their measured cost per window"}
    else:
        cols = needs_frequencies(estimator)
        kw = (lambda rows: {"freqs": np.stack([labels[c][rows] for c in cols], 1)}) \
            if cols else (lambda rows: {})
        fit_kw = kw(tr)
        if {"X_val", "y_val"} <= set(inspect.signature(estimator.fit).parameters):
            fit_kw.update(X_val=x[va], y_val=y[va])  # early stopping, checkpoint choice
        t0 = time.perf_counter()
        with sklearn.config_context(enable_metadata_routing=True):
            estimator.fit(x[tr], y[tr], **fit_kw)
            train_s = time.perf_counter() - t0
            t1 = time.perf_counter()
            proba = estimator.predict_proba(x[te], **kw(te))
        infer_s = time.perf_counter() - t1
        classes = estimator.classes_
        extra = {key: getattr(estimator, attr) for key, attr in _REPORTED.items()
                 if hasattr(estimator, attr)}
    metrics = evaluate(task, y[te], proba, classes, len(class_names), sizes, labels["snr_db"][te])
    record = {
        "model": model_name, "task": task, "split": split, "seed": seed,
        "metrics": metrics, "class_names": class_names,
        "train_seconds": train_s, "inference_seconds": infer_s,
        "inference_windows_per_second": len(te) / max(infer_s, 1e-9),
        "n_train": int(len(tr)), "n_val": int(len(va)), "n_test": int(len(te)),
        "held_out": sp.held_out, **extra,
        "dataset": {"path": data_dir, "name": manifest["name"],
                    "dataset_hash": manifest["dataset_hash"], "rows": manifest["rows"]},
        "git_commit": git_commit(), "brsbench_version": brsbench.__version__,
        "config": config,
    }
    write_json_atomic(path, record)
    return record
