"""Training torch models as classifiers: seeded, early-stopped on validation, checkpointed.

``TorchClassifier`` is a scikit-learn classifier (``BaseEstimator``, ``ClassifierMixin``, as
skorch's ``NeuralNetClassifier``): ``get_params``/``set_params``, ``clone`` and pipelines work,
and the harness treats CNNs and feature pipelines alike. Its ``fit`` takes the validation set
as ``X_val``/``y_val``, which the harness passes to any estimator whose ``fit`` names them.
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
import torch
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.validation import check_is_fitted
from torch import nn

from brsbench.errors import UserError, invalid, is_number
from brsbench.files import atomic_path

from .adaptation import (ADAPTATIONS, IN_LOOP, InLoopAdaptation, select_pseudo_labels)
from .cnn import ResNet1D, WDCNN, n_parameters

MODULES: dict[str, Callable[..., nn.Module]] = {"wdcnn": WDCNN, "resnet1d": ResNet1D}
#: what a torch model may see of a window (``represent``)
REPRESENTATIONS = ("raw", "envelope", "log_envelope", "envelope_spectrum", "spectrum")


def represent(x: np.ndarray, representation: str, sample_rate_hz: float | None) -> np.ndarray:
    """A window as a model sees it, of the window's own length, by the project's one spectra
    module: ``raw``; ``envelope`` (the Hilbert envelope of the signal band-passed to
    ``ENVELOPE_BAND_HZ``); ``log_envelope`` (its logarithm); ``envelope_spectrum`` (the
    amplitude spectrum of the envelope, zero-padded to twice the window, the first ``n``
    bins: 0 to Nyquist); ``spectrum`` (the same of the raw window)."""
    from brsbench.analysis.spectra import ENVELOPE_BAND_HZ, amplitude_spectrum, envelope

    if representation not in REPRESENTATIONS:
        raise UserError(f"representation must be one of {list(REPRESENTATIONS)}, got "
                        f"{representation!r}")
    x = np.asarray(x, dtype=np.float32)
    if representation == "raw":
        return x
    if sample_rate_hz is None:
        raise UserError(f"representation={representation!r} needs sample_rate_hz (the "
                        "harness passes the dataset's)")
    n = x.shape[-1]
    out = np.empty_like(x)
    for s in range(0, len(x), 1024):  # float64 temporaries stay bounded
        block = x[s:s + 1024].astype(np.float64)
        if representation != "spectrum":
            block = envelope(block, sample_rate_hz, ENVELOPE_BAND_HZ)
        if representation == "log_envelope":
            block = np.log(block + 1e-12 * (np.abs(block).max() + 1e-30))
        elif representation in ("envelope_spectrum", "spectrum"):
            block = amplitude_spectrum(block, sample_rate_hz, n_fft=2 * n)[1][..., :n]
        out[s:s + 1024] = block
    return out


def standardize(x: np.ndarray, scale: np.ndarray | None = None) -> np.ndarray:
    """Each window and channel to zero mean; then divided by ``scale`` (per channel, from the
    training windows), or by its own standard deviation when ``scale`` is None."""
    x = np.asarray(x, dtype=np.float32)
    x = x - x.mean(axis=-1, keepdims=True)
    if scale is None:
        return x / (x.std(axis=-1, keepdims=True) + 1e-12)
    return x / scale


def _log_rms_scale(x: np.ndarray) -> np.ndarray:
    """Per channel: the geometric mean of the training windows' RMS, shape (1, n_channels, 1)."""
    rms = np.sqrt((np.asarray(x, np.float64) ** 2).mean(axis=-1)) + 1e-30
    return np.exp(np.log(rms).mean(axis=0))[None, :, None].astype(np.float32)


class TorchClassifier(ClassifierMixin, BaseEstimator):
    """A torch module trained by Adam with cross-entropy, early-stopped on validation loss.

    ``module``: ``wdcnn`` or ``resnet1d`` (or a callable ``(n_channels, n_classes,
    n_timepoints) -> nn.Module``). Training is deterministic on CPU for a given ``seed``; CUDA
    is used when ``device='auto'`` finds it. The best epoch's weights are kept (and saved to
    ``checkpoint_path`` when given, loaded back with ``weights_only=True``). ``max_steps``
    stops after that many optimiser steps (for smoke tests). ``input_scale``: ``dataset``
    divides every window by one scale per channel from the training windows, keeping the
    amplitude that grows with defect size; ``window`` scales each window to unit variance (the
    network's own input scaling, after the harness' ``normalize`` of ``BenchConfig``, a
    different thing: hence another name). ``adabn``: the model declares that it takes the
    target domain's unlabelled windows (``brsbench_inputs``), and ``fit`` ends with
    :meth:`adapt` on them (AdaBN, Li et al. 2018, the WDCNN paper's adaptation baseline): the
    harness hands them over for a sim-to-real split, whose real windows they are.

    The recipe beyond the published one: ``representation`` (``represent``: raw, envelope,
    log_envelope, envelope_spectrum, spectrum); ``class_weight='balanced'`` (cross-entropy
    weighted by inverse class frequency); ``schedule='cosine'`` (the learning rate annealed to
    0 over ``epochs``); ``select='val_macro_f1'`` (keep the epoch of the best validation
    macro-F1 rather than loss; ``patience=None`` trains the whole epoch budget); ``shift``
    (each training window circularly shifted by a random offset per epoch). ``speed_input``:
    the window's shaft speed as one more input channel (the side information the feature
    models read as their frequencies); ``fit``, ``predict_proba`` and ``adapt`` then take
    ``speed=`` (Hz).

    ``adaptation`` (unsupervised domain adaptation to the target's unlabelled windows, which
    the harness gives a model declaring ``target_windows``, as it does for every value but
    ``none``; ``brsbench.models.adaptation``): ``none``; ``adabn`` (as ``adabn=True``, which
    stays its alias); ``dann`` (a domain classifier on the penultimate features behind a
    gradient-reversal layer, source batches against target batches of the same size, the
    reversal ``dann_weight`` times ``2 / (1 + exp(-10 p)) - 1`` at training progress ``p``;
    Ganin & Lempitsky 2015); ``coral`` (``coral_weight`` times the CORAL loss of the source
    and target batches' penultimate features; Sun & Saenko 2016); ``self_training`` (after the
    source training, ``self_training_rounds`` rounds of: label the target windows whose
    largest probability is at least ``self_training_threshold`` by the model's prediction,
    class-balanced (``select_pseudo_labels``, at most ``self_training_max_per_class`` a
    class), then train ``self_training_epochs`` epochs on the source and those windows, a
    round kept only where its best epoch beats the synthetic validation so far). For
    ``dann`` and ``coral`` each step runs one batch of source and target windows together
    (batch norm sees both, as in the Transfer-Learning-Library's DANN). The epoch (and a
    self-training round's epoch) is still chosen on the synthetic validation set alone;
    without target windows (a split of one dataset) the model trains as ``none``. The domain
    head exists only in training: the saved weights are the network's.
    """

    def __init__(self, module: Any = "wdcnn", module_kwargs: dict | None = None,
                 epochs: int = 30, batch_size: int = 64, lr: float = 1e-3,
                 weight_decay: float = 1e-4, patience: int = 5, seed: int = 0,
                 device: str = "auto", max_steps: int | None = None,
                 checkpoint_path: str | None = None, progress: bool = False,
                 input_scale: str = "dataset", sample_rate_hz: float | None = None,
                 adabn: bool = False, representation: str = "raw",
                 class_weight: str | None = None, schedule: str | None = None,
                 select: str = "val_loss", shift: bool = False, speed_input: bool = False,
                 adaptation: str = "none", dann_weight: float = 1.0, coral_weight: float = 1.0,
                 self_training_threshold: float = 0.9, self_training_rounds: int = 2,
                 self_training_epochs: int = 3, self_training_max_per_class: int | None = None):
        self.module = module
        self.module_kwargs = module_kwargs
        self.epochs = epochs
        self.batch_size = batch_size
        self.lr = lr
        self.weight_decay = weight_decay
        self.patience = patience
        self.seed = seed
        self.device = device
        self.max_steps = max_steps
        self.checkpoint_path = checkpoint_path
        self.progress = progress
        self.input_scale = input_scale
        self.sample_rate_hz = sample_rate_hz
        self.adabn = adabn
        self.representation = representation
        self.class_weight = class_weight
        self.schedule = schedule
        self.select = select
        self.shift = shift
        self.speed_input = speed_input
        self.adaptation = adaptation
        self.dann_weight = dann_weight
        self.coral_weight = coral_weight
        self.self_training_threshold = self_training_threshold
        self.self_training_rounds = self_training_rounds
        self.self_training_epochs = self_training_epochs
        self.self_training_max_per_class = self_training_max_per_class

    def _device(self) -> torch.device:
        if self.device == "auto":
            return torch.device("cuda" if torch.cuda.is_available() else "cpu")
        return torch.device(self.device)

    def _build(self, n_channels: int, n_classes: int, n_timepoints: int) -> nn.Module:
        factory = MODULES.get(self.module, self.module) if isinstance(self.module, str) \
            else self.module
        if isinstance(factory, str):
            raise UserError(f"module must be one of {sorted(MODULES)} or a callable, got "
                            f"{self.module!r}")
        return factory(n_channels=n_channels, n_classes=n_classes, n_timepoints=n_timepoints,
                       **(self.module_kwargs or {}))

    def _inputs(self, X, speed=None) -> np.ndarray:
        """Windows as the network sees them: the representation, then the scale (and the
        speed channel, with ``speed_input``)."""
        return self._with_speed(self._scaled(represent(X, self.representation,
                                                       self.sample_rate_hz)), speed)

    def _scaled(self, R: np.ndarray) -> np.ndarray:
        """A represented window scaled as in training: by the per-channel offset and scale of
        a representation whose level is information, else by ``standardize``."""
        if self.offset_ is not None:
            return (R - self.offset_) / self.scale_
        return standardize(R, self.scale_)

    def _with_speed(self, R: np.ndarray, speed) -> np.ndarray:
        """``speed_input``: one more channel, constant over each window, holding its log
        shaft frequency standardised over the training windows."""
        if not self.speed_input:
            return R
        if speed is None:
            raise UserError("speed_input=True needs each window's shaft frequency: pass "
                            "speed= (the harness passes the fs_hz column)")
        z = (np.log(np.asarray(speed, dtype=np.float64)) - self.speed_stats_[0]) \
            / self.speed_stats_[1]
        col = np.broadcast_to(z.astype(np.float32)[:, None, None], (len(R), 1, R.shape[-1]))
        return np.concatenate([R, col], axis=1)

    def _check_recipe(self) -> None:
        if self.input_scale not in ("dataset", "window"):
            raise UserError(f"input_scale must be 'dataset' or 'window', got "
                            f"{self.input_scale!r}")
        if self.class_weight not in (None, "balanced"):
            raise UserError(f"class_weight must be null or 'balanced', got "
                            f"{self.class_weight!r}")
        if self.schedule not in (None, "cosine"):
            raise UserError(f"schedule must be null or 'cosine', got {self.schedule!r}")
        if self.select not in ("val_loss", "val_macro_f1"):
            raise UserError(f"select must be 'val_loss' or 'val_macro_f1', got "
                            f"{self.select!r}")
        self._method()
        for key in ("dann_weight", "coral_weight"):
            value = getattr(self, key)
            if not (is_number(value) and value >= 0):
                raise invalid(key, value, "a number >= 0", f"e.g. model.estimator.{key}=1.0 "
                              "(0 leaves the adaptation's loss out)")
        value = self.self_training_threshold
        if not (is_number(value) and 0 < value <= 1):
            raise invalid("self_training_threshold", value, "a probability in (0, 1]",
                          "e.g. model.estimator.self_training_threshold=0.9")
        for key in ("self_training_rounds", "self_training_epochs",
                    "self_training_max_per_class"):
            value = getattr(self, key)
            if value is None and key.endswith("per_class"):
                continue
            if not (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
                raise invalid(key, value, "a whole number >= 1" + (
                    " or null" if key.endswith("per_class") else ""),
                              f"e.g. model.estimator.{key}=" + (
                                  "null (no cap but the balance)" if key.endswith("per_class")
                                  else "2"))

    def _method(self) -> str:
        """The adaptation in effect: ``adaptation``, with ``adabn=True`` its alias ``adabn``."""
        if self.adaptation not in ADAPTATIONS:
            raise invalid("adaptation", self.adaptation, f"one of {list(ADAPTATIONS)}",
                          "e.g. model.estimator.adaptation=dann (conf/model/wdcnn_dann.yaml)")
        if self.adabn and self.adaptation not in ("none", "adabn"):
            raise invalid("adabn", self.adabn, f"false with adaptation={self.adaptation!r}",
                          "adabn=true is adaptation=adabn, one adaptation at a time; set "
                          "model.estimator.adabn=false")
        return "adabn" if self.adabn else self.adaptation

    @property
    def brsbench_inputs(self) -> frozenset:
        """What the harness may give ``fit`` beyond ``(X, y)`` (``benchmark.INPUTS``): the
        validation windows (epoch choice), a checkpoint path and progress always; the shaft
        speed with ``speed_input``; the target's unlabelled windows with every ``adaptation``
        but ``none`` (and with ``adabn``)."""
        return frozenset({"validation", "checkpoint", "progress"}
                         | ({"speed"} if self.speed_input else set())
                         | ({"target_windows"} if self._method() != "none" else set()))

    def fit(self, X, y, X_val=None, y_val=None, speed=None, speed_val=None, X_target=None,
            speed_target=None):
        """Train on ``(X, y)``, choosing the epoch on ``(X_val, y_val)``, adapting to
        ``X_target`` (the target domain's unlabelled windows, ``speed_target`` their shaft
        speeds) by ``adaptation``: AdaBN ends with :meth:`adapt` on them (``_fit`` checks
        the recipe)."""
        method = self._method()
        self._fit(X, y, X_val, y_val, speed, speed_val,
                  X_target if method in (*IN_LOOP, "self_training") else None, speed_target)
        if method == "adabn" and X_target is not None:
            self.adapt(X_target, speed=speed_target)
        return self

    def _fit(self, X, y, X_val=None, y_val=None, speed=None, speed_val=None, X_target=None,
             speed_target=None):
        self._check_recipe()
        method = self._method()
        R = represent(X, self.representation, self.sample_rate_hz)
        self.offset_ = None
        if self.representation != "raw" and self.input_scale == "dataset":
            # an envelope or a spectrum carries the level in its mean, which removing each
            # window's mean would lose: one offset and scale per channel, from the training set
            self.offset_ = R.mean(axis=(0, 2), keepdims=True)
            self.scale_ = R.std(axis=(0, 2), keepdims=True) + 1e-12
        else:
            self.scale_ = _log_rms_scale(R) if self.input_scale == "dataset" else None
        X = self._scaled(R)
        del R
        if self.speed_input and speed is not None:  # (without it _with_speed says what is due)
            logs = np.log(np.asarray(speed, dtype=np.float64))
            self.speed_stats_ = (float(logs.mean()), float(logs.std()) or 1.0)
        X = self._with_speed(X, speed)
        y = np.asarray(y)
        self.classes_ = np.unique(y)
        index = {c: i for i, c in enumerate(self.classes_)}
        yi = np.array([index[c] for c in y], dtype=np.int64)
        has_val = X_val is not None and len(X_val) > 0
        Xv = yv = None
        if has_val:
            keep = np.isin(y_val, self.classes_)  # classes unseen in training cannot be scored
            Xv = torch.from_numpy(self._inputs(
                np.asarray(X_val)[keep],
                None if speed_val is None else np.asarray(speed_val)[keep]))
            yv = torch.from_numpy(np.array([index[c] for c in np.asarray(y_val)[keep]],
                                           dtype=np.int64))
            has_val = len(yv) > 0
        # the target's windows as the network sees them (scaled as the source's): no label
        Xg = None
        if X_target is not None and len(X_target) >= 2 and method != "none":
            Xg = torch.from_numpy(self._inputs(X_target, speed_target))
        self.n_target_windows_ = 0 if Xg is None else int(len(Xg))
        dev = self._device()
        torch.manual_seed(self.seed)
        gen = torch.Generator().manual_seed(self.seed)
        deterministic = torch.are_deterministic_algorithms_enabled()
        torch.use_deterministic_algorithms(True, warn_only=True)
        adapt = None
        try:
            self.input_shape_ = (int(X.shape[1]), int(X.shape[2]))
            net = self._build(X.shape[1], len(self.classes_), X.shape[2]).to(dev)
            self.n_params_ = n_parameters(net)
            Xt, yt = torch.from_numpy(X), torch.from_numpy(yi)
            if method in IN_LOOP and Xg is not None:
                # built after the network, so that the network's initial weights are the
                # same as without adaptation; the target batches have their own stream
                n_batches = sum(1 for s in range(0, len(Xt), self.batch_size)
                                if min(self.batch_size, len(Xt) - s) >= 2)
                total = self.epochs * n_batches
                if self.max_steps is not None:
                    total = min(total, self.max_steps)
                adapt = InLoopAdaptation(
                    method, net, len(self.classes_), Xg,
                    self.dann_weight if method == "dann" else self.coral_weight,
                    seed=self.seed, total_steps=total, device=dev)
            params = list(net.parameters()) + ([] if adapt is None else adapt.parameters())
            opt = torch.optim.Adam(params, lr=self.lr, weight_decay=self.weight_decay)
            sched = (torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=self.epochs)
                     if self.schedule == "cosine" else None)
            weight = None
            if self.class_weight == "balanced":
                counts = np.bincount(yi, minlength=len(self.classes_)).astype(np.float64)
                weight = torch.tensor(len(yi) / (len(counts) * np.maximum(counts, 1)),
                                      dtype=torch.float32, device=dev)
            run = _Run(dev=dev, gen=gen, loss_fn=nn.CrossEntropyLoss(weight=weight),
                       eval_loss=nn.CrossEntropyLoss(),  # validation loss, unweighted
                       Xv=Xv, yv=yv, has_val=has_val)
            self.history_ = []
            t0 = time.perf_counter()
            got = self._epochs(net, opt, sched, Xt, yt, self.epochs, self.patience, run, adapt)
            seen = got["seen"]
            if got["best_state"] is not None:
                net.load_state_dict(got["best_state"])
            if adapt is not None:
                adapt.remove()
                adapt = None
            if method == "self_training" and Xg is not None:
                seen += self._self_train(net, Xt, yt, Xg, run, got["best"])
            self.train_seconds_ = time.perf_counter() - t0
            self.train_windows_per_second_ = seen / max(self.train_seconds_, 1e-9)
            self.epochs_run_ = len(self.history_)
            if self.checkpoint_path:
                with atomic_path(self.checkpoint_path) as tmp:
                    torch.save(net.state_dict(), tmp)
                net.load_state_dict(torch.load(self.checkpoint_path, weights_only=True,
                                               map_location=dev))
            self.net_ = net.eval()
        finally:
            if adapt is not None:
                adapt.remove()
            torch.use_deterministic_algorithms(deterministic)
        return self

    def _epochs(self, net, opt, sched, Xt, yt, epochs: int, patience: int | None, run: "_Run",
                adapt: InLoopAdaptation | None = None, tag: dict | None = None) -> dict:
        """Up to ``epochs`` epochs of Adam on ``(Xt, yt)`` (with ``adapt``'s loss on target
        batches beside each batch), each scored on the validation set, appended to
        ``history_`` (with ``tag``'s keys); stops after ``patience`` epochs without a better
        score, or at ``max_steps``. Returns the best epoch's state, and the windows seen."""
        from sklearn.metrics import f1_score
        from tqdm.auto import tqdm

        dev, gen, loss_fn = run.dev, run.gen, run.loss_fn
        n_time = Xt.shape[-1]
        best, best_state, bad, steps, seen = -np.inf, None, 0, 0, 0
        bar = tqdm(range(epochs), desc=f"{self.module}", disable=not self.progress,
                   leave=False)
        for epoch in bar:
            net.train()
            order = torch.randperm(len(Xt), generator=gen)
            total, extra = 0.0, 0.0
            for s in range(0, len(order), self.batch_size):
                idx = order[s:s + self.batch_size]
                if len(idx) < 2:  # batch norm needs two windows
                    continue
                xb, yb = Xt[idx], yt[idx]
                if self.shift:  # a random circular shift per window
                    off = torch.randint(0, n_time, (len(idx), 1), generator=gen)
                    cols = (torch.arange(n_time)[None, :] + off) % n_time
                    xb = xb.gather(2, cols[:, None, :].expand(-1, xb.shape[1], -1))
                xb, yb = xb.to(dev), yb.to(dev)
                opt.zero_grad()
                if adapt is None:
                    loss = loss_fn(net(xb), yb)
                    full = loss
                else:
                    loss, more, full = adapt.losses(net, xb, yb, loss_fn)
                    extra += more.item() * len(idx)
                full.backward()
                opt.step()
                total += loss.item() * len(idx)
                seen += len(idx)
                steps += 1
                if self.max_steps is not None and steps >= self.max_steps:
                    break
            if sched is not None:
                sched.step()
            entry = {**(tag or {}), "epoch": len(self.history_),
                     "train_loss": total / max(len(Xt), 1)}
            if adapt is not None:
                entry[f"{adapt.method}_loss"] = extra / max(len(Xt), 1)
            if run.has_val:
                entry["val_loss"], pred = self._evaluate(net, run.Xv, run.yv, run.eval_loss,
                                                         dev)
                entry["val_macro_f1"] = float(f1_score(run.yv.numpy(), pred, average="macro"))
            else:
                entry["val_loss"] = entry["train_loss"]
            self.history_.append(entry)
            score = (entry["val_macro_f1"] if self.select == "val_macro_f1" and run.has_val
                     else -entry["val_loss"])
            bar.set_postfix(val_loss=f"{entry['val_loss']:.4f}")
            if score > best + 1e-6:
                best, best_state, bad = score, copy.deepcopy(net.state_dict()), 0
                self.best_epoch_ = entry["epoch"]
                self.val_macro_f1_ = entry.get("val_macro_f1")
            else:
                bad += 1
            if (patience is not None and bad >= patience) or (
                    self.max_steps is not None and steps >= self.max_steps):
                break
        return {"best_state": best_state, "seen": seen, "best": best}

    def _self_train(self, net, Xt, yt, Xg, run: "_Run", best: float) -> int:
        """Self-training's rounds after the source training: pseudo-label ``Xg`` by the
        network's own confident predictions (``select_pseudo_labels``), then train
        ``self_training_epochs`` epochs on the source windows and those, and keep the round's
        best epoch only where it beats ``best``, the best synthetic validation score so far
        (the source training's, then each kept round's); else the network stays as it was.
        No target label is read anywhere. Records each round in ``self_training_`` (with
        ``kept``) and its rows and classes in ``pseudo_labels_``; returns the windows seen."""
        self.self_training_, self.pseudo_labels_ = [], []
        seen = 0
        for r in range(self.self_training_rounds):
            rows, labels = select_pseudo_labels(self._net_proba(net, Xg),
                                                self.self_training_threshold,
                                                self.self_training_max_per_class)
            self.pseudo_labels_.append((rows, labels))
            self.self_training_.append({
                "round": r, "pseudo_labelled": int(len(rows)),
                "per_class": np.bincount(labels, minlength=len(self.classes_)).tolist()})
            if len(rows) == 0:  # nothing confident: further rounds would find the same
                break
            Xc = torch.cat([Xt, Xg[torch.from_numpy(rows)]])
            yc = torch.cat([yt, torch.from_numpy(labels)])
            opt = torch.optim.Adam(net.parameters(), lr=self.lr, weight_decay=self.weight_decay)
            before = (copy.deepcopy(net.state_dict()), getattr(self, "best_epoch_", None),
                      getattr(self, "val_macro_f1_", None))
            got = self._epochs(net, opt, None, Xc, yc, self.self_training_epochs, None, run,
                               tag={"round": r})
            seen += got["seen"]
            # without validation windows the score is a training loss, on another set each
            # round: no comparison, every round kept
            kept = got["best_state"] is not None and (not run.has_val
                                                      or got["best"] > best + 1e-6)
            score = float(got["best"])
            self.self_training_[-1].update(kept=bool(kept),
                                           validation=score if math.isfinite(score) else None)
            if kept:
                best = got["best"]
                net.load_state_dict(got["best_state"])
            else:  # a round that does not beat the validation so far is undone
                net.load_state_dict(before[0])
                self.best_epoch_, self.val_macro_f1_ = before[1], before[2]
        return seen

    def _net_proba(self, net, Xs: torch.Tensor) -> np.ndarray:
        """The class probabilities of scaled windows ``Xs`` by ``net`` in evaluation mode."""
        dev = self._device()
        net.eval()
        out = []
        with torch.no_grad():
            for s in range(0, len(Xs), 512):
                out.append(torch.softmax(net(Xs[s:s + 512].to(dev)), dim=1).cpu().numpy())
        return np.concatenate(out) if out else np.empty((0, len(self.classes_)))

    @staticmethod
    def _evaluate(net, Xv, yv, loss_fn, dev) -> tuple[float, np.ndarray]:
        """Validation loss and predicted classes."""
        net.eval()
        total, preds = 0.0, []
        with torch.no_grad():
            for s in range(0, len(Xv), 512):
                out = net(Xv[s:s + 512].to(dev))
                total += float(loss_fn(out, yv[s:s + 512].to(dev))) * len(yv[s:s + 512])
                preds.append(out.argmax(dim=1).cpu().numpy())
        return total / len(yv), np.concatenate(preds)

    def predict_proba(self, X, speed=None) -> np.ndarray:
        check_is_fitted(self, "net_")
        return self._net_proba(self.net_, torch.from_numpy(self._inputs(X, speed)))

    def predict(self, X, speed=None) -> np.ndarray:
        return self.classes_[self.predict_proba(X, speed).argmax(axis=1)]

    def adapt(self, X, speed=None) -> "TorchClassifier":
        """AdaBN: re-estimate every batch-norm layer's running mean and variance on ``X``
        (unlabelled windows of the target domain), weights unchanged. The statistics are the
        exact averages over ``X`` (cumulative moving average, in batches of 512)."""
        check_is_fitted(self, "net_")
        Xt = torch.from_numpy(self._inputs(X, speed))
        bns = [m for m in self.net_.modules() if isinstance(m, (nn.BatchNorm1d, nn.BatchNorm2d))]
        if not bns or len(Xt) < 2:
            return self
        saved = [m.momentum for m in bns]
        dev = self._device()
        for m in bns:
            m.reset_running_stats()
            m.momentum = None  # cumulative: every batch weighs by its size
        self.net_.train()
        try:
            with torch.no_grad():
                for s in range(0, len(Xt), 512):
                    xb = Xt[s:s + 512]
                    if len(xb) >= 2:
                        self.net_(xb.to(dev))
        finally:
            for m, mom in zip(bns, saved):
                m.momentum = mom
            self.net_.eval()
        return self

    # ---------------------------------------------------------------- saving and loading

    def export_state(self) -> tuple[dict, dict]:
        """``(description, state_dict)`` of a fitted model: the description is plain JSON
        (the parameters, classes, scale and input shape), the state dict the weights, for
        ``torch.save`` and ``torch.load(weights_only=True)``. A module given as a callable is
        recorded by its import path."""
        check_is_fitted(self, "net_")
        params = {k: v for k, v in self.get_params(deep=False).items()
                  if k not in ("checkpoint_path", "progress")}
        if not isinstance(params["module"], str):
            fn = params["module"]
            params["module"] = f"{fn.__module__}:{getattr(fn, '__qualname__', fn.__name__)}"
        desc = {"params": params, "classes": self.classes_.tolist(),
                "scale": None if self.scale_ is None else self.scale_.ravel().tolist(),
                "offset": None if self.offset_ is None else self.offset_.ravel().tolist(),
                "speed_stats": list(getattr(self, "speed_stats_", ())) or None,
                "input_shape": list(self.input_shape_)}
        return desc, self.net_.state_dict()

    @classmethod
    def from_state(cls, desc: dict, state_dict: dict, module: Any = None,
                   source: str = "the model description",
                   weights_source: str = "the weights") -> "TorchClassifier":
        """The fitted model ``export_state`` described, rebuilt around its weights.

        ``desc`` is someone else's file until checked (``source`` names it in every refusal,
        ``weights_source`` the weights' file): each field must be of its plain JSON type, and
        it may name as its network only one of ``MODULES``. A model of an outside network
        names that network's import path, which is never imported from here: the caller
        passes the network as ``module`` (an import path ``pkg.mod:Name`` or the callable
        itself), as the user gives it."""
        def bad(key, value, expected):
            return invalid(f"{source}: torch.{key}", value, expected,
                           "the file was damaged or edited; re-save the model with "
                           "brsbench-bench ... save_model=true")

        params = desc.get("params")
        if not isinstance(params, dict):
            raise bad("params", params, "an object of the model's parameters")
        if isinstance(params, dict) and "normalize" in params and "input_scale" not in params:
            # a model.json saved before the parameter was renamed (``normalize``, which named
            # the harness' recording scaling too): the same values, under the new name
            params = {("input_scale" if k == "normalize" else k): v for k, v in params.items()}
        known = set(cls._get_param_names()) - {"checkpoint_path", "progress"}
        unknown = sorted(set(params) - known)
        if unknown:
            raise bad("params", unknown, f"parameters among {sorted(known)}")
        for key, value in params.items():
            if key != "module_kwargs" and not _plain(value):
                raise bad(f"params.{key}", value, "a plain value (number, string, boolean, "
                          "null)")
        kwargs = params.get("module_kwargs")
        if kwargs is not None and not (isinstance(kwargs, dict) and all(
                isinstance(k, str) and (_plain(v) or (isinstance(v, list)
                                                      and all(_plain(e) for e in v)))
                for k, v in kwargs.items())):
            raise bad("params.module_kwargs", kwargs, "null or an object of plain values "
                      "(numbers, strings, booleans, null, lists of those)")
        params = dict(params)
        named = params.get("module", "wdcnn")
        if named in MODULES:
            if module is not None:
                raise UserError(f"module={module!r} names a network of your own, and "
                                f"{source} is a {named} (a registered network); leave "
                                "module out")
        elif isinstance(named, str) and ":" in named:
            if module is None:
                raise UserError(f"{source} was trained on the network {named!r}, which is "
                                "not one of brsbench's and is never imported because a file "
                                f"names it; if you trust it, pass module={named} "
                                "(brsbench-predict ... module=..., or load_model(path, "
                                "module=...))")
            params["module"] = resolve_module(module)
        else:
            raise bad("params.module", named, f"one of {sorted(MODULES)}, or the import path "
                      "pkg.mod:Name of an outside network")
        classes = desc.get("classes")
        if not (isinstance(classes, list) and classes and all(
                isinstance(c, int) and not isinstance(c, bool) and c >= 0 for c in classes)
                and len(set(classes)) == len(classes)):
            raise bad("classes", classes, "a list of distinct class indices (whole numbers "
                      ">= 0)")
        shape = desc.get("input_shape")
        if not (isinstance(shape, list) and len(shape) == 2 and all(
                isinstance(n, int) and not isinstance(n, bool) and n > 0 for n in shape)):
            raise bad("input_shape", shape, "[channels, samples], two positive whole numbers")
        n_channels = shape[0] - (1 if params.get("speed_input") else 0)
        for key in ("scale", "offset"):
            value = desc.get(key)
            if value is not None and not (isinstance(value, list) and len(value) == n_channels
                                          and all(is_number(v) for v in value)):
                raise bad(key, value, f"null or {n_channels} numbers (one per channel)")
        stats = desc.get("speed_stats")
        if params.get("speed_input") and not (isinstance(stats, list) and len(stats) == 2
                                              and all(is_number(v) for v in stats)
                                              and stats[1] > 0):
            raise bad("speed_stats", stats, "[mean, standard deviation > 0] of the log shaft "
                      "frequency (speed_input=true)")
        if params.get("representation", "raw") not in REPRESENTATIONS:
            raise bad("params.representation", params["representation"],
                      f"one of {list(REPRESENTATIONS)}")
        est = cls(**params)
        try:
            est._check_recipe()
            est._device()
        except (ValueError, RuntimeError) as err:
            raise UserError(f"{source}: {err}; re-save the model with brsbench-bench ... "
                            "save_model=true") from None
        est.classes_ = np.asarray(classes)
        if stats:
            est.speed_stats_ = tuple(stats)
        est.offset_ = (None if desc.get("offset") is None else
                       np.asarray(desc["offset"], np.float32)[None, :, None])
        est.scale_ = (None if desc.get("scale") is None else
                      np.asarray(desc["scale"], np.float32)[None, :, None])
        est.input_shape_ = tuple(shape)
        dims = (est.input_shape_[0], len(est.classes_), est.input_shape_[1])
        try:
            # first on torch's meta device, which allocates nothing: the file's sizes must be
            # the weights' shapes before a byte is allocated (a file asking for a network of
            # a terabyte is refused, not attempted)
            with torch.device("meta"):
                shapes = {k: tuple(v.shape) for k, v in est._build(*dims).state_dict().items()}
        except (TypeError, ValueError, RuntimeError) as err:
            # the user's network does not take the file's arguments
            raise UserError(f"{est.module!r} does not build from {source}'s module_kwargs "
                            f"{kwargs} ({' '.join(str(err).split())[:200]}); pass module= the "
                            "network the model was trained on") from None
        given = {k: tuple(v.shape) for k, v in state_dict.items()
                 if isinstance(v, torch.Tensor)}
        if shapes != given or len(given) != len(state_dict):
            wrong = sorted(set(shapes.items()) ^ set(given.items()))[:3]
            raise UserError(f"{weights_source} does not fit the network {named!r} of {source} "
                            f"(differing weights, e.g. {wrong}); re-save the model with "
                            "brsbench-bench ... save_model=true, or pass module= the network "
                            "it was trained on")
        net = est._build(*dims)
        try:
            net.load_state_dict(state_dict)
        except RuntimeError as err:
            detail = " ".join(str(err).split())
            raise UserError(f"{weights_source} does not fit the network {named!r} of "
                            f"{source} ({detail[:300]}); re-save the model with "
                            "brsbench-bench ... save_model=true, or pass module= the "
                            "network it was trained on") from None
        est.net_ = net.to(est._device()).eval()
        return est


@dataclass
class _Run:
    """What every epoch of one ``fit`` shares: the device, the random stream of batch orders
    and shifts, the training and validation losses and the validation set."""

    dev: torch.device
    gen: torch.Generator
    loss_fn: nn.Module
    eval_loss: nn.Module
    Xv: torch.Tensor | None
    yv: torch.Tensor | None
    has_val: bool


def _plain(value: Any) -> bool:
    """A JSON scalar: a finite number, a string, a boolean or null."""
    return value is None or isinstance(value, (str, bool)) or is_number(value)


def resolve_module(module: Any) -> Callable[..., nn.Module]:
    """The user's own network: a callable, or its import path ``pkg.mod:Name`` (the user's
    word, never a file's)."""
    if callable(module):
        return module
    if not (isinstance(module, str) and ":" in module):
        raise invalid("module", module, "the import path pkg.mod:Name of your network",
                      "e.g. module=mynets:TinyNet (the module on the Python path)")
    import importlib

    mod, _, name = module.partition(":")
    try:
        obj = importlib.import_module(mod)
        for part in name.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError) as err:
        raise UserError(f"module={module} cannot be imported ({err}); put its module on "
                        "the Python path (PYTHONPATH) or fix the name") from None
    if not callable(obj):
        raise invalid("module", module, "a callable (n_channels, n_classes, n_timepoints) "
                      "-> nn.Module", "name the network's class or factory")
    return obj
