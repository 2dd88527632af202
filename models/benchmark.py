"""The benchmark harness: one (model, task, split, seed) -> one results record.

The model is a config node with ``_target_`` (``conf/model/*.yaml``): any scikit-learn-style
classifier, a pipeline over the 3D feature transformers, or a :class:`TorchClassifier`. A run
is a :class:`RunSpec` (built from the validated ``BenchConfig``) taken through small stages,
each its own function: ``prepare`` loads the dataset once per process and splits it by
simulation with the split's own seed (every model and seed meets the same test simulations);
``build_test_set`` takes the split's test part, or a real dataset with its checks; a
:class:`FitStrategy` (``CachedFeatures`` for a pipeline whose feature stage is computed once
for all rows, ``GeneralEstimator`` for any other) trains on ``train`` (torch models choose
their epoch on ``val``); ``evaluate`` scores ``test``; :class:`Sim2RealStep`, only for the
split that asks for it, adds the controls, the placebo and the per-recording figures. The
:class:`~brsbench.models.record.ResultRecord` is written to
``<results_dir>/<task>/<split>/<model>/seed<k>.json`` atomically, with the per-window
predictions, bootstrap intervals and the hashes that say which data it was scored on.

What a model takes beyond ``(X, y)`` it declares (``INPUTS``, ``declared_inputs``); the run
never reads a ``fit`` signature, and has no branch per kind of model.
"""

from __future__ import annotations

import contextlib
import hashlib
import inspect
import json
import os
import subprocess
import time
import types
import uuid
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import sklearn
from sklearn.base import clone
from sklearn.pipeline import Pipeline

import brsbench
from brsbench.config import BenchConfig
from brsbench.datasets.read import read_manifest
from brsbench.datasets.splits import make_split, rig_space
from brsbench.errors import UserError, invalid
from brsbench.files import atomic_path, write_json_atomic

from .classical import iter_estimators, needs_frequencies
# re-exported for the callers that read a dataset through the harness  # noqa: F401
from .data import (NORMALIZE, NORMALIZE_CHOICE, check_compatible, content_hash,  # noqa: F401
                   claim_load_seconds, dataset_info, inputs, load, recording_groups, rows_hash,
                   window_keys)
from .features import Signal3D
from . import history as H
from .persist import adaptation_of, model_dir_of
from .persist import save_model as save_model_to
from .record import PHASES, TARGET_PARTS, ResultRecord
from .sim2real import (MARGIN, PLACEBO_FACTOR, control_features, control_proba, corrections,
                       fit_controls, per_recording, placebo_frequencies)
from .tasks import (BOOTSTRAP, balanced_accuracy, class_of, full_proba, macro_f1, targets,
                    task_rows, test_metrics)


@dataclass(frozen=True)
class RunSpec:
    """One run, typed: what ``run`` was given as 17 keyword arguments. ``from_config`` builds
    it from a validated ``BenchConfig``."""

    model_name: str
    data_dir: str
    results_dir: str
    task: str
    split: str
    seed: int
    split_kwargs: dict = field(default_factory=dict)
    config: dict | None = None
    progress: bool = False
    normalize: str = "none"
    save_model: bool = False
    split_seed: int = 0
    n_threads: int | None = None
    feature_cache: str | None = None
    max_train_windows: int | None = None
    max_val_windows: int | None = None

    @classmethod
    def from_config(cls, cfg: BenchConfig, conf: dict | None = None,
                    feature_cache: str | None = None, progress: bool = True) -> "RunSpec":
        """The spec of a ``brsbench-bench`` run (``cfg`` checked by ``config.load``; ``conf``,
        the whole resolved config, recorded as it was given)."""
        split = dict(cfg.split)
        name = split.pop("name")
        return cls(model_name=cfg.model["name"], data_dir=cfg.data_dir,
                   results_dir=cfg.results_dir, task=cfg.task["name"], split=name,
                   seed=cfg.seed, split_kwargs=split, config=conf, progress=progress,
                   normalize=cfg.normalize, save_model=cfg.save_model,
                   split_seed=cfg.split_seed, n_threads=cfg.n_threads,
                   feature_cache=feature_cache, max_train_windows=cfg.max_train_windows,
                   max_val_windows=cfg.max_val_windows)

    @property
    def path(self) -> str:
        return result_path(self.results_dir, self.task, self.split, self.model_name,
                           self.seed)


#: What a model may take beyond ``(X, y)``, each given only to a model that declares it:
#: ``validation`` (``X_val``, ``y_val``: early stopping, the epoch's choice), ``groups`` (the
#: simulation of each training row, for grouped CV inside ``fit``), ``speed`` (``speed=`` the
#: shaft frequency in Hz, to ``fit``, ``predict_proba`` and with ``validation`` as
#: ``speed_val``), ``target_windows`` (``X_target``: the target domain's unlabelled windows, for
#: adaptation: AdaBN, DANN, Deep CORAL, self-training, CORAL on the lines; never their labels;
#: with ``speed`` their ``speed_target``, and for a model that reads envelope lines their
#: ``freqs_target``, which takes the uncached path and whose placebo is a clone fitted again
#: to the target read at the placebo's frequencies), ``checkpoint`` (a
#: ``checkpoint_path`` parameter set beside the record) and ``progress`` (a ``progress``
#: parameter set when the run shows progress).
INPUTS = frozenset({"validation", "groups", "speed", "target_windows", "checkpoint",
                    "progress"})


def declared_inputs(estimator) -> frozenset:
    """What ``estimator`` declares it takes, in its ``brsbench_inputs`` attribute (a set of
    ``INPUTS``; a property where it depends on the parameters, as ``TorchClassifier``'s).

    A declared attribute rather than scikit-learn's tags or ``set_fit_request``: tags hold a
    fixed set of fields, and a custom one means subclassing ``Tags``; metadata routing sends
    per-sample metadata through meta-estimators, which neither a checkpoint path, nor progress,
    nor target windows (rows of another dataset) are, and a consumer's default requests come
    from its ``fit`` signature again. One attribute, read here and nowhere else, says it in the
    model's own words, and an outside model without it gets ``(X, y)`` (and its frequencies)."""
    got = getattr(estimator, "brsbench_inputs", frozenset())
    got = frozenset(got)
    unknown = sorted(got - INPUTS)
    if unknown:
        raise UserError(f"{type(estimator).__name__}.brsbench_inputs declares {unknown}, "
                        f"which the harness does not give; declare among {sorted(INPUTS)}")
    return got


@dataclass
class Prepared:
    """The dataset of a run, loaded and split: every row's windows (as the run scales them),
    labels and targets, and the training and validation rows (subsampled, if asked)."""

    x: np.ndarray
    labels: dict
    meta: dict
    manifest: dict
    split: Any  # brsbench.datasets.splits' split: train, val, test, held_out
    y: np.ndarray
    class_names: list
    sizes: Any
    train: np.ndarray
    val: np.ndarray
    train_subsample: dict | None
    val_subsample: dict | None

    def rows(self, ids: np.ndarray) -> dict:
        return {k: v[ids] for k, v in self.labels.items()}


def split_keys(name: str | None = None) -> frozenset:
    """The keys split ``name``'s config may hold beyond its name, as ``conf/split/<name>.yaml``
    gives them; without a name (or a split without a config), every key a split reads:
    ``make_split``'s own and the sim-to-real step's (``Sim2RealStep.KEYS``)."""
    from importlib.resources import files

    from omegaconf import OmegaConf

    path = files("brsbench.conf") / "split" / f"{name}.yaml"
    if name is not None and path.is_file():
        return frozenset(k for k in OmegaConf.load(str(path)) if k != "name")
    params = inspect.signature(make_split).parameters
    own = {k for k in params if k not in ("labels", "name", "seed", "rig")}
    return frozenset(own | set(Sim2RealStep.KEYS))


def check_split_keys(split: dict, name: str | None = None) -> None:
    """Refuse a key split ``name`` does not read (one Hydra appended with ``+``, a
    misspelling, another split's key) by its name, before anything is read."""
    name = split.get("name", name)
    # the sim-to-real keys and validation elsewhere are refused where they are read, with
    # what they need (split=sim2real)
    known = split_keys(name) | set(Sim2RealStep.KEYS) | {"validation"}
    unknown = sorted(k for k in split if k != "name" and k not in known)
    if unknown:
        raise UserError(f"split.{unknown[0]} (= {split[unknown[0]]!r}) is not a key of "
                        f"split={name}; its keys are {sorted(split_keys(name))}: check its "
                        "spelling (conf/split/*.yaml give each split's)")


def prepare(spec: RunSpec) -> Prepared:
    """Stage 1: check the spec, load the dataset and split it."""
    NORMALIZE_CHOICE.check("normalize", spec.normalize)
    check_split_keys(spec.split_kwargs, spec.split)
    if spec.task == "size" and spec.split == "size_shift":
        raise UserError("split=size_shift is a detection split: its test defects are sizes "
                        "unseen in training, so a size classifier cannot name them; use "
                        "task=detect or task=diagnose, or another split for task=size")
    Sim2RealStep.check(spec)
    _, labels, meta, manifest = load(spec.data_dir)
    kwargs = {k: v for k, v in spec.split_kwargs.items() if k not in Sim2RealStep.KEYS}
    # the rig space is read (and the metadata's entries checked) only where it is used
    rig = (rig_space(meta.get("randomized")) if kwargs.get("validation") == "rig_shift"
           else None)
    sp = make_split(labels, spec.split, spec.split_seed, rig=rig, **kwargs)
    y, class_names, sizes = targets(spec.task, labels, meta)
    # the rows the task poses (the ball tasks leave race defects out), in every part
    posed = y >= 0
    # a model too slow for the whole training (or validation) set on the machine at hand: a
    # random subset of its windows (the run's seed), said in the record; the test set unchanged
    tr, subsampled = _subsample(sp.train[posed[sp.train]], spec.max_train_windows,
                                [spec.seed, 0x5AB])
    va, val_subsampled = _subsample(sp.val[posed[sp.val]], spec.max_val_windows,
                                    [spec.seed, 0x5AC])
    if len(tr) == 0:
        raise UserError(f"split={spec.split} leaves the train part empty on {spec.data_dir}; "
                        "use a dataset with more simulations")
    return Prepared(x=inputs(spec.data_dir, spec.normalize), labels=labels, meta=meta,
                    manifest=manifest, split=sp, y=y, class_names=class_names, sizes=sizes,
                    train=tr, val=va, train_subsample=subsampled, val_subsample=val_subsampled)


def build_test_set(spec: RunSpec, data: Prepared) -> "TestSet":
    """Stage 2: the rows the model is scored on: the split's test part, or (the sim-to-real
    step's) every window of a real dataset that the task poses."""
    if Sim2RealStep.applies(spec):
        test = Sim2RealStep.test_set(spec, data)
    else:
        te = test_part(data.split, data.labels, spec.task)
        test = TestSet(x=data.x[te], labels=data.rows(te), y=data.y[te],
                       data_dir=spec.data_dir, rows=te,
                       excluded=int(len(data.split.test) - len(te)))
    if len(test.y) == 0:
        raise UserError(f"split={spec.split} leaves the test part empty on {spec.data_dir}; "
                        "use a dataset with more simulations")
    return test


class FitStrategy(Protocol):
    """How a model is trained and applied: ``fit`` returns the training seconds,
    ``predict_proba`` the probabilities of a test set with the seconds it took, ``placebo``
    those with its frequencies swapped (None for a model that reads none)."""

    estimator: Any
    classes_: np.ndarray

    def fit(self, spec: RunSpec, data: Prepared, test: "TestSet") -> float: ...

    def predict_proba(self, test: "TestSet") -> tuple[np.ndarray, float]: ...

    def placebo(self, test: "TestSet") -> np.ndarray | None: ...

    def reported(self) -> dict: ...


def _freqs_kw(cols, labels):
    return {"freqs": np.stack([labels[c] for c in cols], 1)} if cols else {}


class CachedFeatures:
    """A pipeline whose first stage is stateless (``_stateless``): its features are computed
    once per dataset content and stage (``_features``, on disk under ``feature_cache``), and
    only the head is trained; the times add the features' measured cost per window."""

    def __init__(self, estimator: Pipeline, feature_cache: str | None = None):
        self.estimator, self.feature_cache = estimator, feature_cache
        self.step, self.head = estimator.steps[0][1], estimator[1:]
        self.cols = needs_frequencies(estimator)

    @staticmethod
    def applies(estimator) -> bool:
        # a pipeline that adapts (CORAL) fits its first stage on the target's windows too:
        # it takes the general path, which hands it them
        return (isinstance(estimator, Pipeline) and _stateless(estimator.steps[0][1])
                and "target_windows" not in declared_inputs(estimator))

    def fit(self, spec: RunSpec, data: Prepared, test: "TestSet") -> float:
        self.normalize = spec.normalize
        feats, self.per_row = _features(spec.data_dir, self.step, spec.normalize,
                                        self.feature_cache)
        with sklearn.config_context(enable_metadata_routing=True):
            # the cache may hold another, equal stage's features: this one learns its shapes
            # too, so that the whole pipeline is fitted (to save, or to apply elsewhere)
            self.step.fit(data.x[:2], None, **_freqs_kw(self.cols, data.rows(np.arange(2))))
            t0 = time.perf_counter()
            self.head.fit(feats[data.train], data.y[data.train])
        self.classes_ = self.head.classes_
        return time.perf_counter() - t0 + self.per_row * len(data.train)

    def predict_proba(self, test: "TestSet") -> tuple[np.ndarray, float]:
        feats = _features(test.data_dir, self.step, self.normalize, self.feature_cache)[0]
        t0 = time.perf_counter()
        with sklearn.config_context(enable_metadata_routing=True):
            proba = self.head.predict_proba(feats[test.rows])
        return proba, time.perf_counter() - t0 + self.per_row * len(test.y)

    def placebo(self, test: "TestSet") -> np.ndarray | None:
        if not self.cols:
            return None
        with sklearn.config_context(enable_metadata_routing=True):
            return self.head.predict_proba(self.step.transform(
                test.x, **placebo_frequencies(_freqs_kw(self.cols, test.labels))))

    def reported(self) -> dict:
        return {"feature_seconds_per_window": self.per_row,
                "note": "features are computed once per process for all rows; train and "
                        "inference times add their measured cost per window"}


#: Fitted attributes reported in the results when an estimator has them (the torch models').
_REPORTED = {"n_params": "n_params_", "epochs": "epochs_run_", "best_epoch": "best_epoch_",
             "validation_macro_f1": "val_macro_f1_",
             "train_windows_per_second": "train_windows_per_second_"}


class GeneralEstimator:
    """Any estimator with ``fit``/``predict_proba``, given what it declares
    (``declared_inputs``) and the frequency columns its envelope lines read."""

    def __init__(self, estimator):
        self.estimator = estimator
        self.takes = declared_inputs(estimator)
        self.cols = needs_frequencies(estimator)

    def _speed(self, labels: dict) -> dict:
        return {"speed": labels["fs_hz"]} if "speed" in self.takes else {}

    def fit_kwargs(self, data: Prepared, test: "TestSet") -> dict:
        """What ``fit`` gets beyond ``(X, y)``: each declared input, never a test label (the
        target's shaft speeds go with its windows: an operating condition the model is also
        given when it predicts, not the fault it is asked about)."""
        tr, va = data.rows(data.train), data.rows(data.val)
        kw = {**_freqs_kw(self.cols, tr), **self._speed(tr)}
        if "validation" in self.takes:
            kw.update(X_val=data.x[data.val], y_val=data.y[data.val])
            kw.update({f"{k}_val": v for k, v in self._speed(va).items()})
        if "groups" in self.takes:
            kw["groups"] = np.asarray(data.labels["sim_id"])[data.train]
        if "target_windows" in self.takes and test.target is not None:
            target, cond = test.target, test.labels
            if isinstance(target, ImportWindows):  # an import's: read now, windows alone
                target, cond = target.windows(), target.conditions(self.cols)
            kw["X_target"] = target  # the windows only: their labels stay in the test set
            # their operating conditions: the shaft's speed, the lines' frequencies
            kw.update({f"{k}_target": v for k, v in {**self._speed(cond),
                                                      **_freqs_kw(self.cols, cond)}.items()})
        return kw

    def fit(self, spec: RunSpec, data: Prepared, test: "TestSet",
            checkpoint: bool = True) -> float:
        """Fit on the training rows, handed what the estimator declares (``test.target``:
        the windows an adapting model adapts to); ``checkpoint=False`` keeps a torch model's
        weights in memory only (a copy fitted for validation, beside the run's own)."""
        if "checkpoint" in self.takes:
            self.estimator.set_params(checkpoint_path=spec.path[:-len(".json")] + ".pt"
                                      if checkpoint else None)
        if "progress" in self.takes and spec.progress:
            self.estimator.set_params(progress=True)
        kw = self.fit_kwargs(data, test)
        t0 = time.perf_counter()
        with sklearn.config_context(enable_metadata_routing=True):
            self.estimator.fit(data.x[data.train], data.y[data.train], **kw)
        self.classes_ = self.estimator.classes_
        # what the placebo of a model that fits its lines to the target is fitted again on
        self._fitted_on = (data, kw) if "freqs_target" in kw else None
        self._placebo_model = None
        return time.perf_counter() - t0

    def predict_proba(self, test: "TestSet") -> tuple[np.ndarray, float]:
        t0 = time.perf_counter()
        with sklearn.config_context(enable_metadata_routing=True):
            proba = self.estimator.predict_proba(test.x, **_freqs_kw(self.cols, test.labels),
                                                 **self._speed(test.labels))
        return proba, time.perf_counter() - t0

    def placebo(self, test: "TestSet") -> np.ndarray | None:
        if not self.cols:
            return None
        with sklearn.config_context(enable_metadata_routing=True):
            return self._placebo().predict_proba(
                test.x, **placebo_frequencies(_freqs_kw(self.cols, test.labels)))

    def _placebo(self):
        """The model that reads its lines at the placebo's frequencies: the fitted one, or,
        for one that fitted its lines to the target's windows (CORAL), a copy fitted again
        to the same windows read at the placebo's frequencies (its training windows at their
        own), so that the placebo is adapted alike; fitted once, for every set it scores."""
        if self._fitted_on is None:
            return self.estimator
        data, kw = self._fitted_on
        if self._placebo_model is None:
            moved = {**kw, "freqs_target": placebo_frequencies(
                {"freqs": kw["freqs_target"]})["freqs"]}
            with sklearn.config_context(enable_metadata_routing=True):
                self._placebo_model = clone(self.estimator).fit(
                    data.x[data.train], data.y[data.train], **moved)
        return self._placebo_model

    def reported(self) -> dict:
        return {key: getattr(self.estimator, attr) for key, attr in _REPORTED.items()
                if hasattr(self.estimator, attr)}


def strategy_for(estimator, spec: RunSpec) -> FitStrategy:
    """Stage 3's choice: the cached features where they apply, else the general path."""
    if CachedFeatures.applies(estimator):
        return CachedFeatures(estimator, spec.feature_cache)
    return GeneralEstimator(estimator)


@dataclass
class Evaluation:
    """What the test set scored: the metrics, the full probabilities, the model's own."""

    metrics: dict
    full: np.ndarray
    proba: np.ndarray
    inference_seconds: float


def evaluate(spec: RunSpec, data: Prepared, test: "TestSet",
             strategy: FitStrategy) -> Evaluation:
    """Stage 4: predict the test set, score it with its bootstrap intervals and save the
    per-window predictions beside the record."""
    proba, infer_s = strategy.predict_proba(test)
    metrics, full = test_metrics(spec.task, test.y, proba, strategy.classes_,
                                 len(data.class_names), data.sizes, test.labels)
    return Evaluation(metrics=metrics, full=full, proba=proba, inference_seconds=infer_s)


class Sim2RealStep:
    """The sim-to-real step, only for ``split=sim2real``: train on ``data_dir`` and test on
    every window the task poses of ``split_kwargs['test_dir']`` (a real dataset, its windows
    also the target a model that declares ``target_windows`` adapts to), beside the controls, the
    placebo and the per-recording figures of ``brsbench.models.sim2real``. The only place that
    asks whether the split is ``sim2real`` (``prepare`` refuses one other pairing, a size task
    on ``size_shift``)."""

    #: the split keys that are the step's, not ``make_split``'s
    KEYS = ("test_dir", "target_part", "target_dir", "history_recordings", "history_fraction",
            "validate_adapted")

    @staticmethod
    def applies(spec: RunSpec) -> bool:
        return spec.split == "sim2real"

    @staticmethod
    def check(spec: RunSpec) -> None:
        """A sim-to-real run names a finished dataset to test on (by its key), and which of
        its windows an adapting model sees."""
        test_dir = spec.split_kwargs.get("test_dir")
        part = spec.split_kwargs.get("target_part", "test")
        target_dir = spec.split_kwargs.get("target_dir")
        if not Sim2RealStep.applies(spec):
            for key in ("target_part", "target_dir", "history_recordings", "history_fraction",
                        "validate_adapted"):
                if spec.split_kwargs.get(key) is not None:
                    raise invalid(f"split.{key}", spec.split_kwargs[key],
                                  "set only with split=sim2real",
                                  "a split of one dataset has no target domain; leave it out")
            return
        adapted = spec.split_kwargs.get("validate_adapted", True)
        if adapted is not None and not isinstance(adapted, bool):
            raise invalid("split.validate_adapted", adapted, "true or false (null: true)",
                          "true (the default) validates a model that adapts as it is used: a "
                          "copy of it adapted to validation windows, unlabelled, as "
                          "split.target_part chooses, scores them; false reads them through "
                          "the model adapted to the real target (and saves the copy's "
                          "training)")
        if part not in TARGET_PARTS:
            raise invalid("split.target_part", part, f"one of {list(TARGET_PARTS)}",
                          "split.target_part=test adapts to every window of the test import "
                          "(transductive), "
                          "first_half to the first half of each recording, scored on the rest, "
                          "dir to every window of split.target_dir")
        if part == "dir" and target_dir in (None, "", "???"):
            raise invalid("split.target_dir", target_dir, "the path of a real dataset",
                          "split.target_part=dir adapts to another import's windows: import "
                          "them with brsbench-import and pass split.target_dir=<its out_dir>")
        if part != "dir" and target_dir not in (None, ""):
            raise invalid("split.target_dir", target_dir, f"unset with split.target_part={part}",
                          "add split.target_part=dir to adapt to it, or leave it out")
        if part == "dir":
            read_manifest(target_dir, "split.target_dir")
        if (spec.split_kwargs.get("history_fraction") is not None
                and spec.split_kwargs.get("history_recordings") is None):
            raise invalid("split.history_fraction", spec.split_kwargs["history_fraction"],
                          "set only with split.history_recordings",
                          "name the healthy recordings it takes a share of "
                          "('split.history_recordings=[97]'), or leave it out")
        if test_dir in (None, "", "???"):
            raise invalid("split.test_dir", test_dir, "the path of a real dataset",
                          "import one with brsbench-import and pass split.test_dir=<its "
                          "out_dir>")
        read_manifest(test_dir, "split.test_dir")  # an unset or unfinished one, by its key

    @staticmethod
    def test_set(spec: RunSpec, data: Prepared) -> "TestSet":
        test = real_test_set(spec.split_kwargs["test_dir"], spec.task, data.meta,
                             spec.normalize, train=(spec.data_dir, data.manifest))
        # the import's healthy-history windows, found once: never scored, never adapted to
        hist = Sim2RealStep.history_rows(spec, data, load(test.data_dir)[1])
        test = Sim2RealStep.without_history(test, hist)
        part = spec.split_kwargs.get("target_part", "test")
        # an adapter's windows of the import are chosen by no label
        if part == "test":  # every window of the import: the test windows among them
            test.target = ImportWindows(test.data_dir, data.meta, spec.normalize,
                                        exclude=hist)
        elif part == "dir":  # another import's windows, handed to a model that adapts
            test.target = TargetWindows(spec.split_kwargs["target_dir"], data.meta,
                                        spec.normalize, test_dir=test.data_dir)
        else:  # first_half: adapt to each recording's first half, score the second
            target = ImportWindows(test.data_dir, data.meta, spec.normalize, half="first",
                                   exclude=hist)
            keep = ~target.rows[test.rows]
            test = TestSet(x=test.x[keep], labels={k: v[keep] for k, v in test.labels.items()},
                           y=test.y[keep], data_dir=test.data_dir, rows=test.rows[keep],
                           excluded=test.excluded + int((~keep).sum()), target=target,
                           history_dropped=test.history_dropped)
        test.target_part = part
        return test

    @staticmethod
    def history_of(spec: RunSpec, data: Prepared) -> tuple[dict | None, str | None]:
        """The target's healthy history and where it is named: ``background`` (the training
        set stands on it: ``brsbench-generate background_dir=``, its manifest's record), or
        ``split`` (``split.history_recordings``: the first ``split.history_fraction`` of
        those recordings of the test set, held out of training and testing alike, read for
        the one-class controls and the ``history`` correction); ``(None, None)`` without
        one. Both at once are refused: the training set already names its history."""
        bg = H.background_of(data.manifest)
        named = spec.split_kwargs.get("history_recordings")
        if bg is not None and named is not None:
            raise invalid("split.history_recordings", named,
                          "unset for a training set built on a healthy history",
                          f"the training set's manifest names its history (background_dir="
                          f"{bg['path']}); leave split.history_recordings out")
        if bg is not None:
            return bg, "background"
        if named is None:
            return None, None
        test_dir = spec.split_kwargs["test_dir"]
        _, labels, _, manifest_r = load(test_dir)
        bg = H.named_history(test_dir, named, spec.split_kwargs.get("history_fraction"),
                             labels, manifest_r, data.class_names)
        posed = task_rows(spec.task, labels)
        cond = np.asarray(labels["condition"]).astype(str) if "condition" in labels else None
        for r in bg["recordings"]:
            rows = np.asarray(labels["recording"]).astype(np.int64) == r["recording"]
            if not posed[rows].any():
                said = sorted(set(cond[rows].tolist())) if cond is not None else []
                # the import's faults are refused before (split_history): what is left here
                # is a recording of unknown condition, or of none given
                why = (f"recording {r['recording']} is of "
                       + ("unknown condition" if said == ["unknown"] else "no condition")
                       + " in the import, and a run tests only recordings whose condition its "
                       "table gives: mark it healthy there (condition healthy, defect_mm 0) "
                       "and import again, or name another")
                raise invalid("split.history_recordings", named,
                              f"recordings whose windows task={spec.task} poses", why)
        return bg, "split"

    @staticmethod
    def history_set(spec: RunSpec, data: Prepared, bg: dict, test: "TestSet") -> "TestSet":
        """The history's windows as a test set of healthy rows (the user's word, no label
        read), scaled and ordered as the test windows are, for the one-class controls and the
        history threshold: read from the test set when it is the history's dataset (a named
        history always is), else from the path the training set's manifest records, whose
        content must be the one it was built on."""
        same = test.history_dropped > 0 or bg.get("source") == "split.history_recordings"
        path = spec.split_kwargs["test_dir"] if same else bg["path"]
        _, labels, meta_r, manifest_r = load(path)
        if content_hash(manifest_r) != bg["content_hash"]:
            raise invalid("background_dir", path,
                          f"the dataset of content hash {bg['content_hash']} the training set "
                          f"was built on", f"it now holds content {content_hash(manifest_r)}; "
                          "import it again as it was, or generate the training set again")
        rows = np.flatnonzero(H.history_mask(bg, labels))
        channels = real_channels(path, "split.test_dir" if same else "background_dir",
                                 data.meta, meta_r)
        healthy = data.class_names.index("healthy")
        return TestSet(x=inputs(path, spec.normalize)[rows][:, channels],
                       labels={k: v[rows] for k, v in labels.items()},
                       y=np.full(len(rows), healthy, dtype=np.int64), data_dir=path,
                       rows=rows)

    @staticmethod
    def history_rows(spec: RunSpec, data: Prepared, labels: dict) -> np.ndarray | None:
        """Which of the test import's windows (``labels``: all of its rows') are the target's
        healthy history (``history_of``), or None where it has none there."""
        bg, kind = Sim2RealStep.history_of(spec, data)
        if bg is None:
            return None
        test_dir = spec.split_kwargs["test_dir"]
        _, _, _, manifest_r = load(test_dir)
        if kind == "background" and not H.check_test_history(bg, test_dir, manifest_r,
                                                               content_hash(manifest_r)):
            return None
        return H.history_mask(bg, labels)

    @staticmethod
    def without_history(test: "TestSet", hist: np.ndarray | None) -> "TestSet":
        """The test set less the target's healthy history (``hist``: ``history_rows`` of the
        whole import): a history window is never a test window (counted in
        ``history_dropped`` and ``excluded``)."""
        if hist is None:
            return test
        keep = ~hist[test.rows]
        dropped = int((~keep).sum())
        return TestSet(x=test.x[keep], labels={k: v[keep] for k, v in test.labels.items()},
                       y=test.y[keep], data_dir=test.data_dir, rows=test.rows[keep],
                       excluded=test.excluded + dropped, history_dropped=dropped)

    @staticmethod
    def add_to(record: ResultRecord, spec: RunSpec, data: Prepared, test: "TestSet",
               strategy: FitStrategy, ev: Evaluation) -> None:
        if not Sim2RealStep.applies(spec):
            return
        record.test_dataset = dataset_info(spec.split_kwargs["test_dir"])
        bg, kind = Sim2RealStep.history_of(spec, data)
        # the history's windows, read once where read: the one-class controls' (detect) and the
        # history threshold's (a named history)
        hist = (Sim2RealStep.history_set(spec, data, bg, test)
                if bg is not None and (kind == "split" or spec.task == "detect") else None)
        one_class = Sim2RealStep.one_class(spec, data, test, hist) if bg else None
        # the controls are fitted, and the placebo and the controls' features computed, once:
        # as they stand here and under the corrections in ``decisions``
        fitted = fit_controls(data.x[data.train], data.y[data.train])
        feats, placebo = control_features(test.x), strategy.placebo(test)
        record.sim2real = _sim2real_record(
            spec.task, fitted, feats, test, ev.proba, placebo, strategy.classes_,
            data.class_names, {k: v for k, v in (one_class or {}).items() if k != "note"})
        # the threshold only on a history the model never trained on (a named one)
        record.sim2real.update(Sim2RealStep.decisions(
            spec, data, test, strategy, ev, fitted, feats, placebo,
            hist if kind == "split" else None))
        # what an adapting model saw of the real set (its windows, never their labels)
        record.sim2real.update(target_part=test.target_part,
                               n_target=int(len(test.target)))
        adapts = "target_windows" in declared_inputs(strategy.estimator)
        if adapts and test.target_part in ("test", "first_half"):  # the whole import's
            record.sim2real["target_scope"] = "import"
        if isinstance(test.target, TargetWindows):
            record.sim2real["target"] = test.target.info()
        if bg is not None:
            record.sim2real["history"] = {
                "named_by": "background_dir" if kind == "background" else
                "split.history_recordings",
                "recordings": [r["recording"] for r in bg["recordings"]],
                **({"background_dir": bg["path"]} if kind == "background" else
                   {"test_dir": bg["path"]}),
                "content_hash": bg["content_hash"],
                "fraction": bg["fraction"], "test_windows_dropped": test.history_dropped,
                "history_windows": sum(len(r["history_windows"]) for r in bg["recordings"]),
                **({"one_class": one_class["note"]} if "note" in one_class else {})}

    @staticmethod
    def decisions(spec: RunSpec, data: Prepared, test: "TestSet", strategy: FitStrategy,
                  ev: Evaluation, fitted: dict, feats: dict, placebo: np.ndarray | None,
                  hist: "TestSet | None" = None) -> dict:
        """The model's score on its validation windows (``validation``: the rig-shift ones by
        default, what a user without real labels can read) and the real score under each
        correction of ``brsbench.models.sim2real.corrections`` (``corrected``), none of which
        reads a real label; and the controls (``fitted``, on the test windows' ``feats``) and
        the ``placebo`` under the same corrections (``controls_corrected``). ``hist``: the
        target's healthy history held out of training (``split.history_recordings``), for
        the ``history`` correction of every one of them."""
        n = len(data.class_names)
        v = {"scheme": spec.split_kwargs.get("validation", "random"),
             "windows": int(len(data.val)), "balanced_accuracy": None}
        full_val, y_val = None, None
        judge = strategy  # what reads the validation windows
        if len(data.val):
            val = TestSet(x=data.x[data.val], labels=data.rows(data.val), y=data.y[data.val],
                          data_dir=spec.data_dir, rows=data.val)
            if "target_windows" in declared_inputs(strategy.estimator):
                judge, val, said = Sim2RealStep.adapted_alike(spec, data, strategy, val)
                v.update(said, windows=int(len(val.y)))
            pv, _ = judge.predict_proba(val)
            full_val, y_val = full_proba(pv, judge.classes_, n), val.y
            v["balanced_accuracy"] = balanced_accuracy(y_val, full_val.argmax(axis=1))
            if spec.task == "detect" and len(np.unique(y_val)) == 2:
                from sklearn.metrics import roc_auc_score
                v["auroc"] = float(roc_auc_score(y_val, full_val[:, 1]))
        counts = np.bincount(data.y[data.train], minlength=n)
        shares = counts / counts.sum()
        if _balanced_weights(strategy):  # its posteriors assume every class equally likely
            counts = (counts > 0).astype(float)
        priors = counts / counts.sum()
        h, u = None, None
        if hist is not None:
            ph = full_proba(strategy.predict_proba(hist)[0], strategy.classes_, n)
            # the history's AUROC is read against the machine's windows that no label chose
            u = Sim2RealStep.unlabelled(spec, data, test)
            pu = (None if u is None else
                  full_proba(strategy.predict_proba(u)[0], strategy.classes_, n))
            h = (ph, int(hist.y[0]), H.PERCENTILE, pu)
        out = {"validation": v,
               "corrected": corrections(test.y, ev.full, full_val, y_val, priors, h)}
        if len(data.val):  # the controls under the same corrections, to beat them there too
            out["controls_corrected"] = Sim2RealStep.corrected_controls(
                data, test, val, strategy, priors, shares, fitted, feats, placebo, hist,
                judge, u)
        return out

    @staticmethod
    def unlabelled(spec: RunSpec, data: Prepared, test: "TestSet") -> "TestSet | None":
        """The machine's windows the history's AUROC is read against (``brsbench.models.
        sim2real.history_auroc``), chosen by no label: every window of the test import less
        the history, whatever its condition, whatever ``split.target_part`` hands an adapter
        (the adapters' target itself with ``test``), as a test set whose ``y`` (-1) is never
        read; None where none is left."""
        t = test.target
        labels = load(test.data_dir)[1]
        if not (type(t) is ImportWindows and test.target_part == "test"):
            hist = Sim2RealStep.history_rows(spec, data, labels)
            t = ImportWindows(test.data_dir, data.meta, spec.normalize, exclude=hist)
        if not len(t):
            return None
        rows = np.flatnonzero(t.rows)
        return TestSet(x=t.windows(), labels={k: np.asarray(v)[rows] for k, v in labels.items()},
                       y=np.full(len(rows), -1), data_dir=t.path, rows=rows)

    @staticmethod
    def validation_parts(spec: RunSpec, labels: dict, y: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray]:
        """Which validation windows (``labels``, ``y``: the validation rows') the copy that
        validates an adapting model adapts to, and which it scores (``adapted_alike``),
        chosen by ``split.target_part``, the simulations and (``dir``) their synthetic
        classes, never a real label; every class keeps a scored window (a class of one
        validation simulation is scored, not adapted to, under ``dir``); refused, naming the
        fix, where it would adapt to under two windows or leave a class unscored. Read
        before any fit (``execute``), so that a refused run writes nothing."""
        part = spec.split_kwargs.get("target_part", "test")
        y = np.asarray(y)
        if part == "test":
            seen = np.ones(len(y), dtype=bool)
        elif part == "first_half":
            seen = first_half(labels)
        else:  # dir: other simulations of the rig-shift region, as another import of the machine
            seen = every_other_simulation(labels, y)  # the first of each class scored
        scored = seen.copy() if part == "test" else ~seen
        if seen.sum() < 2 or set(np.unique(y[scored]).tolist()) != set(np.unique(y).tolist()):
            raise invalid("split.validate_adapted", True, "false for this validation set, or "
                          "a validation set an adapter can be validated on",
                          f"split.target_part={part} adapts the copy that validates model "
                          f"{spec.model_name!r} to {int(seen.sum())} of the {len(y)} "
                          f"validation windows and scores {int(scored.sum())} (of "
                          f"{len(np.unique(y[scored]))} of the {len(np.unique(y))} classes): "
                          "it needs two or more to adapt to and every class to score. Generate "
                          "more simulations (or windows per simulation), or pass "
                          "split.validate_adapted=false")
        return seen, scored

    @staticmethod
    def adapted_alike(spec: RunSpec, data: Prepared, strategy: FitStrategy,
                      val: "TestSet") -> tuple[FitStrategy, "TestSet", dict]:
        """What validates a model that adapts (``split.validate_adapted``, true by default or
        null): a copy of it fitted as the run fitted it, on the same training windows, but
        adapted to validation windows (their windows and operating conditions, never their
        labels) where the run's model adapted to the real target, as ``split.target_part``
        chose those (``validation_parts``: ``test``, every validation window, each then
        scored, transductive as the run's test windows are; ``first_half``, the first half in
        time of each validation simulation, the second halves scored; ``dir``, every other
        validation simulation of each class, the others scored). Returns the copy, the
        validation windows it scores (the model's validation score, its val offsets and its
        controls' are read on them) and what the record says of it; so that the pick and the
        offsets read the model as it is used on a machine it has not seen (the model adapted
        to the real target reads the validation rigs through the real machine's statistics,
        which no use of it does). A torch copy chooses its epoch on the validation windows
        it is given, as every torch model's validation does. With the option false,
        ``(strategy, val, {"adapted": False})``: the model adapted to the real target reads
        every validation window."""
        if spec.split_kwargs.get("validate_adapted") is False:
            return strategy, val, {"adapted": False}
        seen, scored = Sim2RealStep.validation_parts(spec, val.labels, val.y)
        part = spec.split_kwargs.get("target_part", "test")

        def rows_of(mask):
            return TestSet(x=val.x[mask], labels={k: np.asarray(v)[mask]
                                                  for k, v in val.labels.items()},
                           y=val.y[mask], data_dir=val.data_dir, rows=val.rows[mask])

        target = rows_of(seen)
        target.target = target.x  # what the copy adapts to: their windows and conditions
        judge = GeneralEstimator(clone(strategy.estimator))
        fit_s = judge.fit(spec, data, target, checkpoint=False)
        return judge, rows_of(scored), {"adapted": True, "adapted_seconds": fit_s,
                                        "adapted_part": part,
                                        "adapted_windows": int(seen.sum())}

    @staticmethod
    def corrected_controls(data: Prepared, test: "TestSet", val: "TestSet",
                           strategy: FitStrategy, priors: np.ndarray, shares: np.ndarray,
                           fitted: dict, f_test: dict, placebo_test: np.ndarray | None,
                           hist: "TestSet | None" = None,
                           judge: FitStrategy | None = None,
                           unlabelled: "TestSet | None" = None) -> dict:
        """The RMS and kurtosis controls (``fitted`` on the training windows, read on the test
        windows' features ``f_test``), and the placebo where the model has one, under each
        correction of ``corrections``: each control's own validation probabilities (on the
        same rig-shift windows) set its offsets, as the model's set the model's, and its own
        probabilities on the history (``hist``) its history threshold. The controls'
        posteriors assume the training class shares, the placebo's the model's. ``judge``:
        the model that read the validation windows (``adapted_alike``; ``strategy`` without
        it), whose placebo reads them too. ``unlabelled``: the windows each one's history's
        AUROC is read against (``unlabelled``), as the model's is."""
        n = len(data.class_names)
        out = {}
        f_val = control_features(val.x)
        f_hist = control_features(hist.x) if hist is not None else None
        u = unlabelled if hist is not None else None
        f_u = control_features(u.x) if u is not None else None

        def on_history(proba_of, proba_u_of):
            return None if hist is None else (proba_of(), int(hist.y[0]), H.PERCENTILE,
                                              None if u is None else proba_u_of())

        for name, rule in fitted.items():
            pv = full_proba(control_proba(rule, f_val[name]), rule.classes_, n)
            pt = full_proba(control_proba(rule, f_test[name]), rule.classes_, n)
            out[name] = corrections(test.y, pt, pv, val.y, shares, on_history(
                lambda: full_proba(control_proba(rule, f_hist[name]), rule.classes_, n),
                lambda: full_proba(control_proba(rule, f_u[name]), rule.classes_, n)))
        if placebo_test is not None:
            judge = judge or strategy
            pv = full_proba(judge.placebo(val), judge.classes_, n)
            pt = full_proba(placebo_test, strategy.classes_, n)
            out["placebo"] = corrections(test.y, pt, pv, val.y, priors, on_history(
                lambda: full_proba(strategy.placebo(hist), strategy.classes_, n),
                lambda: full_proba(strategy.placebo(u), strategy.classes_, n)))
        return out

    @staticmethod
    def one_class(spec: RunSpec, data: Prepared, test: "TestSet", hist: "TestSet") -> dict:
        """The one-class controls of a healthy history, fitted on its windows (``hist``)
        alone (no label of any set) and scored on the test windows: detect only."""
        if spec.task != "detect":
            return H.one_class_record(spec.task, None, test.x, None, test.y)
        from .classical import LINE_COLUMNS

        def freqs_of(s):
            return np.stack([np.asarray(s.labels[c], dtype=np.float64) for c in LINE_COLUMNS], 1)

        controls = H.OneClassControls(float(data.meta["config"]["sample_rate_hz"]),
                                      random_state=spec.seed).fit(hist.x, freqs_of(hist))
        freqs = freqs_of(test)
        return H.one_class_record(spec.task, controls, test.x, freqs, test.y)


def _balanced_weights(strategy: FitStrategy) -> bool:
    """Whether the model (a pipeline's last step) was trained with balanced class weights."""
    est = getattr(strategy, "estimator", None)
    if isinstance(est, Pipeline):
        est = est.steps[-1][1]
    return getattr(est, "class_weight", None) == "balanced"


def make_record(spec: RunSpec, data: Prepared, test: "TestSet", strategy: FitStrategy,
                ev: Evaluation, train_s: float, predictions: str) -> ResultRecord:
    """Stage 5: the results record of a run (the sim-to-real step adds its part)."""
    infer_s = ev.inference_seconds
    return ResultRecord(
        model=spec.model_name, task=spec.task, split=spec.split, seed=spec.seed,
        metrics=ev.metrics, class_names=data.class_names, normalize=spec.normalize,
        train_seconds=train_s, inference_seconds=infer_s,
        inference_windows_per_second=len(test.y) / max(infer_s, 1e-9),
        n_train=int(len(data.train)), n_val=int(len(data.val)), n_test=int(len(test.y)),
        n_test_excluded=test.excluded, held_out=data.split.held_out,
        train_subsample=data.train_subsample, val_subsample=data.val_subsample,
        split_seed=spec.split_seed, test_rows_hash=rows_hash(test.labels),
        n_test_simulations=int(len(np.unique(test.labels["sim_id"]))),
        bootstrap=dict(BOOTSTRAP), predictions=os.path.basename(predictions),
        dataset=dataset_info(spec.data_dir), machine=machine(),
        git_commit=git_commit(), brsbench_version=brsbench.__version__, config=spec.config,
        **strategy.reported())


def execute(spec: RunSpec, estimator: Any) -> ResultRecord:
    """Train and evaluate one model through the stages; write and return its record.

    The split is drawn with ``split_seed`` (fixed by default), not the model's ``seed``: every
    model and seed is tested on the same simulations, whose keys' hash the record holds with
    the dataset's content hash, the CPU and (torch models) the thread count, fixed to
    ``n_threads`` when given (torch's results depend on it). ``save_model`` stores the fitted
    model beside the record (``brsbench.models.persist``), with the run's id in both. The
    record's ``timing`` holds each stage's wall-clock seconds (``record.PHASES``)."""
    adapts = "target_windows" in declared_inputs(estimator)
    if adapts and not Sim2RealStep.applies(spec):
        raise invalid("split", spec.split, "sim2real for model " + repr(spec.model_name),
                      "it adapts to a real target's unlabelled windows, which only "
                      "split=sim2real split.test_dir=<an import> gives; a split of one "
                      "dataset would train it as its source model under its name. Use "
                      "split=sim2real, or the model without adaptation (e.g. model=wdcnn)")
    clock = _Clock()
    with clock("prepare_s"):
        data = prepare(spec)
    with clock("test_set_s"):
        test = build_test_set(spec, data)
    if adapts and (test.target is None or len(test.target) < 2):
        part = spec.split_kwargs.get("target_part", "test")
        raise invalid("split.target_part", part, "a part that holds at least 2 windows for "
                      f"model {spec.model_name!r}",
                      f"it holds {0 if test.target is None else len(test.target)}: an adapter "
                      "needs two or more windows to adapt to (it would train as its source "
                      "model). Import more of the recordings, or adapt to another import "
                      "with split.target_part=dir split.target_dir=<it>")
    if (adapts and len(data.val) and Sim2RealStep.applies(spec)
            and spec.split_kwargs.get("validate_adapted") is not False):
        # the windows the copy that validates it adapts to, checked before anything is fitted
        Sim2RealStep.validation_parts(spec, data.rows(data.val), data.y[data.val])
    torch_settings = _torch_settings(estimator, spec.n_threads)
    strategy = strategy_for(estimator, spec)
    with clock("fit_s"):
        train_s = strategy.fit(spec, data, test)
    with clock("write_s"):
        saved = (_save(estimator, spec, data, strategy.cols, test if adapts else None)
                 if spec.save_model else {})
    with clock("evaluate_s"):
        ev = evaluate(spec, data, test, strategy)
    with clock("write_s"):
        predictions = save_predictions(spec.path, test.labels, test.y, ev.full,
                                       data.class_names)
    record = make_record(spec, data, test, strategy, ev, train_s, predictions)
    record.torch = torch_settings
    record.model_dir, record.model_id = saved.get("model_dir"), saved.get("model_id")
    with clock("sim2real_s"):
        Sim2RealStep.add_to(record, spec, data, test, strategy, ev)
    record.timing = clock.done()
    write_json_atomic(spec.path, record.to_dict())
    return record


class _Clock:
    """Wall-clock seconds per stage of one run (a stage timed twice adds up); the features
    computed within a stage (``_compute_features``, never a cache read) are taken out of it
    and counted as ``features_s``, and the datasets read (``data.load``, before the run or in
    it) as ``load_s``; ``total_s`` the whole run with its reading but its record's writing."""

    def __init__(self):
        self.t0, self.phases = time.perf_counter(), {p: 0.0 for p in PHASES}
        self.before = claim_load_seconds()  # read by the command before the run began

    @contextlib.contextmanager
    def __call__(self, phase: str):
        t, f = time.perf_counter(), _FEATURE_SECONDS[0]
        try:
            yield
        finally:
            features = _FEATURE_SECONDS[0] - f
            loaded = claim_load_seconds()
            self.phases[phase] += time.perf_counter() - t - features - loaded
            self.phases["features_s"] += features
            self.phases["load_s"] += loaded

    def done(self) -> dict:
        self.phases["load_s"] += self.before
        self.phases["total_s"] = time.perf_counter() - self.t0 + self.before
        return {k: round(max(v, 0.0), 4) for k, v in self.phases.items()}


def run(model_name: str, estimator: Any, **spec: Any) -> dict:
    """``execute`` with the spec's fields as keywords (``RunSpec``: ``data_dir``,
    ``results_dir``, ``task``, ``split``, ``seed``, ...): the record's JSON form, as it is on
    disk. ``normalize='recording'`` scales every window by its recording's RMS first (every
    model); ``max_train_windows``/``max_val_windows`` train (validate) on a random subset of
    the windows, recorded as ``train_subsample``/``val_subsample``; the test set is never
    subsampled. A pipeline's stateless feature stage is computed once per dataset content and
    stage (on disk under ``feature_cache``, when given)."""
    if spec.get("split_kwargs") is None:
        spec["split_kwargs"] = {}
    return execute(RunSpec(model_name=model_name, **spec), estimator).to_dict()


_FEATURES: dict = {}
#: bump when a feature transformer's output changes: the disk cache keys on it
FEATURES_VERSION = 2  # 2: the kurtogram band filtered as the fixed band is (6d47500)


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


#: seconds this process spent computing features (``_compute_features``), for ``_Clock``
_FEATURE_SECONDS = [0.0]


def _compute_features(data_dir: str, step, normalize: str = "none") -> tuple[np.ndarray, float]:
    """(features of every row, seconds per row it took)."""
    x = inputs(data_dir, normalize)
    _, labels, _, _ = load(data_dir)
    cols = needs_frequencies(step)
    kw = {"freqs": np.stack([labels[c] for c in cols], axis=1)} if cols else {}
    t0 = time.perf_counter()
    with sklearn.config_context(enable_metadata_routing=True):
        feats = step.fit(x[:2], None, **{k: v[:2] for k, v in kw.items()}).transform(x, **kw)
    spent = time.perf_counter() - t0
    _FEATURE_SECONDS[0] += spent
    return feats, spent / len(x)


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


#: a model's name: it names one folder under the results directory
MODEL_NAME = r"[A-Za-z0-9][A-Za-z0-9_.+-]*"


def check_model_name(model: Any, key: str = "model.name") -> str:
    """A model name that names one folder under the results directory (no path, no ``..``);
    ``key`` names the setting it came from in the message."""
    import re

    if not isinstance(model, str) or not re.fullmatch(MODEL_NAME, model) or ".." in model:
        raise UserError(f"{key} must be a name of letters, digits and _.+- (it names the "
                        f"results folder), got {model!r}; e.g. my_cnn")
    return model


def result_path(results_dir: str, task: str, split: str, model: str, seed: int) -> str:
    """Where a run's record goes; every writer of a record (the bench, brsbench-score) builds
    it here, so no model name writes outside ``results_dir``."""
    return os.path.join(results_dir, task, split, check_model_name(model), f"seed{seed}.json")


@dataclass
class TestSet:
    """The rows a model is scored on: windows, labels, targets, and where they come from."""

    x: np.ndarray
    labels: dict
    y: np.ndarray
    data_dir: str
    rows: np.ndarray  # of the test rows, in the dataset data_dir
    excluded: int = 0  # windows left out (race faults, sizes the training set lacks)
    #: the target domain's unlabelled windows, for a model that adapts to them: a real
    #: import's (the sim-to-real step sets it: ``ImportWindows``, read when a model adapts);
    #: None for a split of one dataset, whose test part is of the training domain
    target: Any = None
    #: test windows left out because the training set stands on them (its healthy history)
    history_dropped: int = 0
    target_part: str | None = None  # which real windows ``target`` holds (TARGET_PARTS)


def test_part(sp, labels: dict, task: str) -> np.ndarray:
    """The rows a split tests ``task`` on: its test part, less the windows the task leaves
    out (the ball tasks, detect and size, leave out race defects)."""
    return sp.test[task_rows(task, labels)[sp.test]]


def real_test_set(test_dir: str, task: str, meta: dict, normalize: str,
                  train: tuple[str, dict] | None = None) -> TestSet:
    """Every window of the dataset ``test_dir`` (a real one, by ``brsbench-import``) that
    ``task`` poses, as a test set for a model trained on a dataset with metadata ``meta``: its
    rate, window and channels must match; the ball tasks leave race faults out (counted), and
    for ``size`` its defect widths must be among the training classes (a window of another
    width is left out and counted); ``diagnose`` takes every window of a known condition (an
    ``unknown`` recording is left out and counted, as by every task). ``train``: the training
    dataset's ``(path, manifest)``, which may share no source file and no content with it."""
    xr, lr, meta_r, manifest_r = load(test_dir)
    check_real_test_set(test_dir, meta_r, manifest_r, train)
    channels = real_channels(test_dir, "split.test_dir", meta, meta_r)
    if task == "size" and not meta.get("class_sizes_mm"):
        targets(task, lr, meta)  # raises the message for a training set without classes
    y = class_of(task, lr, meta.get("class_sizes_mm"))
    keep = y >= 0
    rows = np.flatnonzero(keep)
    if not len(rows):
        conds = sorted(set(np.asarray(lr.get("condition", [])).astype(str).tolist()))
        raise invalid("split.test_dir", test_dir, f"recordings that task={task} can score",
                      f"its recordings' conditions are {conds}, none a class of {task} (an "
                      "'unknown' one has no label to score); test on labelled recordings, "
                      "or apply a saved model to these with brsbench-predict")
    x = inputs(test_dir, normalize)[rows][:, channels]
    return TestSet(x=x, labels={k: v[rows] for k, v in lr.items()}, y=y[rows],
                   data_dir=test_dir, rows=rows, excluded=int(len(keep) - len(rows)))


class ImportWindows:
    """The windows of a real import an adapting model sees (``split.target_part=test``: every
    window of the test import, whatever its condition, ``unknown`` included: which windows a
    task scores is chosen by their labels, which an adapter sees never is; ``half="first"``,
    the first half in time of each of its recordings, ``first_half``), less the healthy
    history's windows (never adapted to, as they are never scored), at the training set's
    channels, read only when a model adapts, and only its windows and their operating
    conditions (``fs_hz`` and the frequency columns a model's lines are read at)."""

    key = "split.test_dir"

    def __init__(self, path: str, meta: dict, normalize: str, half: str | None = None,
                 exclude: np.ndarray | None = None) -> None:
        self.path, self._normalize = path, normalize
        _, labels, meta_r, self.manifest = load(path)
        self._channels = real_channels(path, self.key, meta, meta_r)
        #: which of the import's rows it holds: all of them, or the first half of each
        #: recording, less the rows ``exclude`` marks (the healthy history's: the first half
        #: is taken of what the history leaves)
        n = int(self.manifest["rows"])
        self.rows = np.ones(n, dtype=bool) if exclude is None else ~np.asarray(exclude)
        if half == "first":
            left = np.flatnonzero(self.rows)
            self.rows = np.zeros(n, dtype=bool)
            self.rows[left[first_half({k: np.asarray(labels[k])[left]
                                       for k in ("sim_id", "window_index")})]] = True

    def __len__(self) -> int:
        return int(self.rows.sum())

    def windows(self) -> np.ndarray:
        return inputs(self.path, self._normalize)[self.rows][:, self._channels]

    def conditions(self, cols=()) -> dict:
        """Its windows' operating conditions: ``fs_hz``, and the frequency columns ``cols``
        a model's lines are read at (refused by key where the import lacks one)."""
        labels = load(self.path)[1]
        missing = [c for c in cols if c not in labels]
        if missing:
            raise invalid(self.key, self.path, f"an import with the columns {missing}",
                          "the model reads its lines there at the bearing's characteristic "
                          "frequencies: import the recordings with their bearing and speed")
        return {c: np.asarray(labels[c])[self.rows] for c in ("fs_hz", *cols)}


class TargetWindows(ImportWindows):
    """Every window of a real import (``split.target_part=dir``, ``split.target_dir``) as the
    target an adapting model sees: read and checked before any fit (a real import, verified as
    every dataset is, at the training set's rate, window and channels), handed only to a model
    that declares ``target_windows``, and only its windows and their operating conditions
    (``ImportWindows.conditions``, as a test window's): no label of it is read, and its
    recordings may be of any condition, ``unknown`` included. It may share files with the
    training set's healthy history (windows, never labels); the files it shares with the test
    set are counted."""

    key = "split.target_dir"

    def __init__(self, target_dir: str, meta: dict, normalize: str,
                 test_dir: str | None = None) -> None:
        _, _, meta_t, manifest_t = load(target_dir)
        check_real(target_dir, "split.target_dir", meta_t, manifest_t, "adapt to those")
        super().__init__(target_dir, meta, normalize)  # every row, at the training channels
        if len(self) < 2:
            raise invalid("split.target_dir", target_dir, "an import of at least 2 windows",
                          f"it holds {len(self)}; an adapting model aligns the statistics of "
                          "many: import more of the machine's recordings")
        self._shared_with_test = 0
        self._same_as_test = False
        if test_dir is not None:  # said in the record: adapting to test files is transductive
            _, _, _, manifest_r = load(test_dir)
            mine = source_shas(manifest_t, "split.target_dir", target_dir)
            theirs = source_shas(manifest_r, "split.test_dir", test_dir)
            # the same shards are the test set itself, whatever its list of sources says
            self._same_as_test = content_hash(manifest_t) == content_hash(manifest_r)
            self._shared_with_test = len(theirs) if self._same_as_test else len(mine & theirs)

    def info(self) -> dict:
        """What the record says of it: the dataset, and how many of its source files (by
        sha256) the test set also holds (adapting to those is transductive)."""
        return {**dataset_info(self.path), "files_shared_with_test": self._shared_with_test,
                "same_as_test": self._same_as_test}


def source_shas(manifest: dict, key: str, path: str) -> set:
    """The sha256s of a real import's source files, as its manifest lists them; a list that is
    not one of mappings with a sha256 each is refused by its key (a damaged or edited
    manifest)."""
    sources = manifest.get("sources", [])
    bad = not isinstance(sources, list) or any(
        not isinstance(s, dict) or not isinstance(s.get("sha256"), str) for s in sources)
    if bad:
        raise UserError(f"{key}={path!r}: its manifest's sources must be a list of files with a "
                        "sha256 each; the dataset is damaged or not brsbench's: import the "
                        "recordings again")
    return {s["sha256"] for s in sources}


def every_other_simulation(labels: dict, y: np.ndarray) -> np.ndarray:
    """Which rows are of every other simulation (``sim_id``) of their class (``y``), in
    ``sim_id`` order from the second: the first simulation of each class, and so every
    class, is left out."""
    sim, y = np.asarray(labels["sim_id"]), np.asarray(y)
    out = np.zeros(len(sim), dtype=bool)
    for c in np.unique(y):
        out |= np.isin(sim, np.unique(sim[y == c])[1::2]) & (y == c)
    return out


def validation_part(data_dir: str, test_dir: str, task: str, seed: int = 0,
                    model_name: str = "script") -> Prepared:
    """The training and validation parts of ``data_dir`` as the sim-to-real boards split it
    (``split=sim2real``: fractions 0.8 / 0.2, rig-shift validation, ``normalize=recording``),
    for a script that reads synthetic windows alone: ``test_dir``, the real import, is named
    because the split asks for one, checked as a board run checks it, and never read."""
    return prepare(RunSpec(model_name=model_name, data_dir=data_dir, results_dir="unused",
                           task=task, split="sim2real", seed=seed, normalize="recording",
                           split_kwargs=dict(test_dir=test_dir, fractions=[0.8, 0.2, 0.0],
                                             validation="rig_shift", target_part="test")))


def first_half(labels: dict) -> np.ndarray:
    """Which rows are in the first half in time of their recording (``sim_id``, one per real
    recording): per recording, its ``n // 2`` windows of the lowest ``window_index`` (an odd
    recording's middle window is in the second half)."""
    sim = np.asarray(labels["sim_id"])
    order = np.lexsort((np.asarray(labels["window_index"]), sim))
    out = np.zeros(len(sim), dtype=bool)
    starts = np.flatnonzero(np.r_[True, sim[order][1:] != sim[order][:-1]])
    for a, b in zip(starts, np.r_[starts[1:], len(sim)]):
        out[order[a:a + (b - a) // 2]] = True
    return out


def check_real(path: str, key: str, meta_r: dict, manifest_r: dict, use: str) -> None:
    """Refuse a dataset given as ``key`` that is not a real import (``use``: what to do with
    the real recordings once imported)."""
    if not (meta_r.get("real") and manifest_r.get("real")):
        raise invalid(key, path, "a real dataset (made by brsbench-import)",
                      f"{path} is synthetic ({manifest_r.get('name')!r}); import the real "
                      f"recordings with brsbench-import and {use}")


def real_channels(path: str, key: str, meta: dict, meta_r: dict) -> list[int]:
    """The columns of a real dataset (given as ``key``) that hold the training set's
    channels, once its rate, window and channels are the training set's (``meta``)."""
    try:
        check_compatible({"sample_rate_hz": float(meta["config"]["sample_rate_hz"]),
                          "window": int(meta["window"]), "channels": list(meta["channels"])},
                         meta_r, path)
    except UserError as err:
        raise UserError(f"{key}: {err}") from None
    return [list(meta_r["channels"]).index(c) for c in meta["channels"]]


def check_real_test_set(test_dir: str, meta_r: dict, manifest_r: dict,
                        train: tuple[str, dict] | None) -> None:
    """Refuse a sim-to-real test set that is not a real import, or that shares a source file
    (by sha256) or its content with the training dataset: a score on it would not measure
    the transfer to a machine the model never saw."""
    check_real(test_dir, "split.test_dir", meta_r, manifest_r, "test on those")
    if train is None:
        return
    train_dir, manifest_t = train
    if content_hash(manifest_t) == content_hash(manifest_r):
        raise invalid("split.test_dir", test_dir, "a dataset other than the training set",
                      f"it holds the same shards as data_dir={train_dir}; test on real "
                      "recordings the model did not train on")
    shared = (source_shas(manifest_t, "data_dir", train_dir)
              & source_shas(manifest_r, "split.test_dir", test_dir))
    if shared:
        files = sorted(str(s.get("file")) for s in manifest_r["sources"] if s["sha256"] in shared)
        raise invalid("split.test_dir", test_dir, "recordings the training set does not hold",
                      f"{len(shared)} source file(s) are in both it and data_dir={train_dir} "
                      f"({files[:5]}); test on recordings kept out of training")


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
    """With torch loaded: fix its thread count (on which a torch model's results depend) and,
    where the estimator is a torch model (the project's or an outside one: ``uses_torch``),
    say so. None for a model that does not use torch, even in a process where an earlier run
    loaded it (a board's worker runs both kinds)."""
    import sys

    if "torch" not in sys.modules:
        return None
    import torch

    from .training import TorchClassifier

    if n_threads is not None:
        torch.set_num_threads(n_threads)
    if not uses_torch(estimator):
        return None
    return {"version": torch.__version__, "threads": torch.get_num_threads(),
            # TorchClassifier trains with torch.use_deterministic_algorithms(True)
            "deterministic_algorithms": isinstance(estimator, TorchClassifier),
            "device": getattr(estimator, "device", None)}


def _from_torch(value) -> bool:
    name = value.__name__ if isinstance(value, types.ModuleType) else getattr(
        value, "__module__", None)
    return isinstance(name, str) and (name == "torch" or name.startswith("torch."))


def uses_torch(estimator) -> bool:
    """Whether a model is built on torch: a :class:`TorchClassifier` among its steps, or a step
    of a class (or a base class) defined in a module that imports torch or something of it."""
    import sys

    from .training import TorchClassifier

    for est in iter_estimators(estimator):
        if isinstance(est, TorchClassifier):
            return True
        for cls in type(est).__mro__:
            mod = sys.modules.get(cls.__module__)
            if mod is not None and (_from_torch(mod) or any(
                    _from_torch(v) for v in list(vars(mod).values()))):
                return True
    return False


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


def _subsample(ids: np.ndarray, limit: int | None, seed) -> tuple[np.ndarray, dict | None]:
    """``ids``, or a random ``limit`` of them (sorted) with ``{"of", "kept"}`` to record."""
    if limit is None or len(ids) <= limit:
        return ids, None
    keep = np.random.default_rng(seed).choice(len(ids), limit, replace=False)
    return np.sort(ids[keep]), {"of": int(len(ids)), "kept": int(limit)}


def _sim2real_record(task, fitted: dict, feats: dict, test: TestSet, proba, placebo, classes,
                     class_names, one_class: dict | None = None) -> dict:
    """The controls (``fitted``: ``fit_controls`` of the training windows, read on the test
    windows' ``control_features``), the placebo and the per-recording figures of a
    sim-to-real result."""
    from sklearn.metrics import roc_auc_score

    n = len(class_names)

    def scores(p, cls):
        full = full_proba(p, cls, n)
        pred = full.argmax(axis=1)
        # macro-F1 beside: the size aim's measure (README, "The sim-to-real board")
        out = {"balanced_accuracy": balanced_accuracy(test.y, pred),
               "macro_f1": macro_f1(test.y, pred)}
        if task == "detect" and len(np.unique(test.y)) == 2:
            out["auroc"] = float(roc_auc_score(test.y, full[:, 1]))
        return out, pred

    controls = {}
    for name, rule in fitted.items():
        controls[name], _ = scores(control_proba(rule, feats[name]), rule.classes_)
    if placebo is not None:
        controls["placebo"], _ = scores(placebo, classes)
    controls.update(one_class or {})  # fitted on the healthy history alone (models/history.py)
    model, pred = scores(proba, classes)
    best = max(c["balanced_accuracy"] for c in controls.values())
    recording = np.asarray(test.labels.get("recording", test.labels["sim_id"]))
    return {"model": model, "controls": controls,
            "beats_controls": bool(model["balanced_accuracy"] > best + MARGIN),
            "margin": MARGIN, "placebo_factor": PLACEBO_FACTOR,
            "per_recording": per_recording(np.asarray(test.labels["sim_id"]), recording,
                                           test.y, pred, class_names)}


def _save(estimator, spec: RunSpec, data: Prepared, cols, test: "TestSet | None" = None) -> dict:
    """Save the fitted model beside the record: ``{"model_dir", "model_id"}`` for the record,
    the id also in the folder's model.json, so that the record and the folder are known to
    be of one run (a later run without save_model leaves an older folder in place). ``test``:
    the test set of a model that adapts, whose target (the real windows it was adapted to) the
    folder's ``adapted_to`` names, so that ``brsbench-predict`` can tell the machine it was
    aligned to from another (``persist.check_target``)."""
    run_id = uuid.uuid4().hex
    meta, manifest, task = data.meta, data.manifest, spec.task
    info = {"model": spec.model_name, "run_id": run_id, "task": task,
            "class_names": data.class_names,
            "sample_rate_hz": float(meta["config"]["sample_rate_hz"]),
            "window": int(meta["window"]), "channels": list(meta["channels"]),
            "normalize": spec.normalize, "frequency_columns": list(cols),
            "class_sizes_mm": meta.get("class_sizes_mm") if task == "size" else None,
            "trained_on": {"name": manifest["name"], "dataset_hash": manifest["dataset_hash"]}}
    bg = manifest.get("background")
    if bg is not None:  # the real windows it trained on, so that predict can leave them out
        info["trained_on"]["background"] = {
            "content_hash": bg["content_hash"],
            "recordings": [{"recording": int(r["recording"]), "sha256": r.get("sha256"),
                            "history_windows": [int(i) for i in r["history_windows"]]}
                           for r in bg["recordings"]]}
    if test is not None and test.target is not None:
        # the manifest the target's windows were read with; the import the run scored
        target, scored = test.target.manifest, dataset_info(test.data_dir)
        info["adapted_to"] = {
            "name": target["name"], "dataset_hash": target["dataset_hash"],
            "content_hash": content_hash(target), "path": test.target.path,
            "test_content_hash": scored["content_hash"], "test_path": test.data_dir,
            "part": test.target_part, "windows": int(len(test.target)),
            "adaptation": adaptation_of(estimator),
            **({"rows": np.flatnonzero(test.target.rows).tolist()}
               if test.target_part == "first_half" else {})}
    return {"model_dir": save_model_to(estimator, model_dir_of(spec.path), info),
            "model_id": run_id}
