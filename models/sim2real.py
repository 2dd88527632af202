"""Train on synthetic data, test on a real machine: the inputs, the controls and the
per-recording figures of ``split=sim2real``.

A model that scores well on real windows proves little by itself: a real set can separate
its classes by a cue no defect makes (one healthy recording that differs from every fault file
in level, say). Every sim-to-real result therefore carries, on the same test windows:

- an **RMS control** and a **kurtosis control**: one feature (the window's log RMS, or its log
  kurtosis), thresholded as the envelope rule thresholds its line (``EnvelopeRule``), fitted
  on the synthetic training windows; with more than two classes (size, diagnose) each window
  gets the class of the interval its score falls in (``control_proba``);
- a **placebo** for models that read the characteristic frequencies (the envelope lines):
  the same model scored with every frequency column multiplied by ``PLACEBO_FACTOR``, so that
  the lines are read where no defect puts them. A model whose placebo scores as well as the
  model learnt the recording, not the defect.

``beats_controls`` is true when the model's balanced accuracy exceeds every control's by
``MARGIN``.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np
from scipy.stats import rankdata

from brsbench.analysis.spectra import time_statistics

from .classical import EnvelopeRule
from .tasks import balanced_accuracy

#: the factor the placebo reads the characteristic frequencies at: far from every harmonic
#: relation of the bearing's lines (fc, fb, bpfo... are no multiples of each other's 1.37)
PLACEBO_FACTOR = 1.37
#: how much a model must beat its best control by (balanced accuracy) to be said to beat it
MARGIN = 0.05


def normalize_by_recording(x: np.ndarray, groups: np.ndarray) -> np.ndarray:
    """Every window divided by the RMS, per channel, of all windows of its recording
    (``groups``: one id per row): the level of a recording, which a real set can confound with
    its class, no longer reaches the model."""
    x = np.asarray(x, dtype=np.float32)
    out = np.empty_like(x)
    _, inverse = np.unique(groups, return_inverse=True, axis=0)
    inverse = inverse.ravel()
    for g in np.unique(inverse):
        rows = inverse == g
        rms = np.sqrt(np.mean(np.square(x[rows], dtype=np.float64), axis=(0, 2)))
        out[rows] = x[rows] / (rms[None, :, None].astype(np.float32) + 1e-30)
    return out


def control_features(x: np.ndarray) -> dict[str, np.ndarray]:
    """Per window: log RMS and log kurtosis, averaged over channels, shape ``(n, 1)`` each."""
    ts = time_statistics(x)
    return {"rms": np.log(ts["rms"] + 1e-30).mean(axis=1, keepdims=True),
            "kurtosis": np.log(ts["kurtosis"] + 1e-30).mean(axis=1, keepdims=True)}


def fit_controls(x_train: np.ndarray, y_train: np.ndarray) -> dict[str, EnvelopeRule]:
    """The RMS and kurtosis thresholds, fitted on the synthetic training windows."""
    return {name: EnvelopeRule().fit(f, y_train)
            for name, f in control_features(x_train).items()}


def control_proba(rule: EnvelopeRule, f: np.ndarray) -> np.ndarray:
    """A control's class probabilities on its feature ``f`` ``(n, 1)``, in ``rule.classes_``'
    order. Two classes: the rule's own (the AUROC reads them; their most probable class is
    the threshold's side). More (the size and diagnose tasks): the class whose interval
    between the thresholds holds the window's score, with certainty. The rule's ordinal
    logistic is scaled by the spread of all the training scores, too flat for a middle class
    to be the most probable even inside its own interval (four classes told apart by their
    level alone scored 0.5 instead of 1.0), which would understate what one feature tells
    and make a control easy to beat."""
    if len(rule.thresholds_) <= 1:
        return rule.predict_proba(f)
    score = np.asarray(f, dtype=np.float64).max(axis=1)
    cls = rule.order_[np.searchsorted(rule.thresholds_, score, side="right")]
    out = np.zeros((len(score), len(rule.classes_)))
    out[np.arange(len(score)), np.searchsorted(rule.classes_, cls)] = 1.0
    return out


def per_recording(groups: np.ndarray, recording: np.ndarray, y: np.ndarray,
                  pred: np.ndarray, class_names: list[str]) -> dict:
    """Per recording: its true class (None where ``y`` is -1, unknown), windows, the share
    of its windows given to each class, and the majority vote; and, over the recordings whose
    class is known, the accuracy and balanced accuracy of the votes."""
    rows = []
    for g in np.unique(groups):
        sel = groups == g
        counts = np.bincount(pred[sel], minlength=len(class_names))
        t = int(y[sel][0])
        rows.append({"recording": int(recording[sel][0]),
                     "true": class_names[t] if t >= 0 else None, "windows": int(sel.sum()),
                     "shares": {c: float(counts[i] / sel.sum())
                                for i, c in enumerate(class_names)},
                     "vote": class_names[int(np.argmax(counts))]})
    out = {"recordings": rows}
    scored = [r for r in rows if r["true"] is not None]
    if scored:
        truth = np.array([r["true"] for r in scored])
        votes = np.array([r["vote"] for r in scored])
        out.update(vote_accuracy=float((truth == votes).mean()),
                   vote_balanced_accuracy=balanced_accuracy(truth, votes))
    return out


def placebo_frequencies(freqs: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {k: np.asarray(v) * PLACEBO_FACTOR for k, v in freqs.items()}


# ---- decisions that transfer: corrections that read no real label ---------------------------
#
# A model's ranking of windows carries across machines more often than its decision does
# (AUROC high, balanced accuracy at chance: every real window's score shifted to one side of
# the synthetic threshold). Two corrections, each reading no real label, are reported beside
# every sim-to-real score, and a third where the machine's healthy history is named:
#
# - ``val_offsets``: per-class offsets added to the log-probabilities, chosen to maximise the
#   balanced accuracy on the rig-shift validation set (synthetic rigs no training simulation
#   reaches; ``brsbench.datasets.splits.rig_shift_region``). With two classes this is the
#   decision threshold chosen on shifted rigs.
# - ``em_prior``: the EM re-estimation of the target's class priors from its unlabelled
#   windows (Saerens, Latinne and Decaestecker, Neural Computation 14, 2002): the posteriors
#   are re-weighted by the ratio of the estimated target priors to the training priors until
#   the priors are the mean of the re-weighted posteriors. It corrects a shift of the class
#   shares, and moves the decision toward the classes the target holds most of.
# - ``history`` (only where a run holds out the target's healthy history, named on the real
#   set by ``split.history_recordings``, never trained on): the healthy class's
#   offset set so that the history's windows, the machine's own healthy ones (never test
#   windows), are called healthy at the one-class controls' percentile (99 %): the model says
#   what a fault looks like, the machine's healthy history where its healthy windows sit. With
#   two classes this is the alarm threshold at the history's 99th percentile of the model's
#   fault score; the other classes keep their decisions among themselves. Its entry also
#   holds the history's AUROC against the machine's unlabelled windows (``history_auroc``,
#   docs/model.md section 24), the figure the board's history pick reads.

#: the floor of a probability before its logarithm (a model's exact zeros stay finite)
LOG_FLOOR = 1e-9
#: offset candidates per class and coordinate sweep (quantiles of the flip points)
N_CANDIDATES = 101
N_SWEEPS = 3


def fit_offsets(proba_val: np.ndarray, y_val: np.ndarray) -> np.ndarray:
    """Per-class offsets ``b`` (``b[0] = 0``) for ``argmax(log p + b)`` that maximise the
    balanced accuracy on the validation windows (``proba_val`` ``(n, K)`` in class-index
    order, ``y_val`` class indices): coordinate ascent, each class's offset tried at the
    quantiles of the values where some window's decision flips to or from it."""
    logp = np.log(np.maximum(np.asarray(proba_val, dtype=np.float64), LOG_FLOOR))
    y = np.asarray(y_val)
    n, k = logp.shape
    b = np.zeros(k)
    best = balanced_accuracy(y, np.argmax(logp + b, axis=1))
    for _ in range(N_SWEEPS):
        moved = False
        for c in range(1, k):
            others = np.delete(logp + b, c, axis=1).max(axis=1)
            flips = others - logp[:, c]  # b_c above this makes class c win window i
            cands = np.unique(np.quantile(flips, np.linspace(0.0, 1.0, N_CANDIDATES)))
            cands = np.r_[cands - 1e-9, cands + 1e-9, 0.0]
            for v in cands:
                trial = b.copy()
                trial[c] = v
                score = balanced_accuracy(y, np.argmax(logp + trial, axis=1))
                if score > best + 1e-12:
                    best, b, moved = score, trial, True
        if not moved:
            break
    return b


def history_offsets(proba_history: np.ndarray, healthy: int, percentile: float) -> np.ndarray:
    """Offsets ``b`` (zero but the ``healthy`` class's) for ``argmax(log p + b)`` that call
    ``percentile`` percent of the history windows (``proba_history`` ``(n, K)``, all of them
    healthy) healthy: ``b[healthy]`` is that percentile of the amounts by which each history
    window's best other class beats healthy, and a hair more (a tie goes to healthy)."""
    flips = fault_score(proba_history, healthy)
    b = np.zeros(np.shape(proba_history)[1])
    b[healthy] = float(np.percentile(flips, percentile)) + 1e-9
    return b


def fault_score(proba: np.ndarray, healthy: int) -> np.ndarray:
    """Per window, by how much (log-probability) its best class other than ``healthy`` beats
    healthy: the score the history threshold thresholds (``history_offsets``), so that an
    AUROC of it ranks the windows as that decision does, at every threshold."""
    logp = np.log(np.maximum(np.asarray(proba, dtype=np.float64), LOG_FLOOR))
    return np.delete(logp, healthy, axis=1).max(axis=1) - logp[:, healthy]


def history_auroc(proba_history: np.ndarray, proba_target: np.ndarray, healthy: int) -> float:
    """The AUROC of the fault score (``fault_score``) between the machine's healthy history
    (``proba_history``, the user's word that it is healthy) and its other windows
    (``proba_target``, unlabelled: no label of theirs is read), ties counted half.

    Where the unlabelled windows hold a share ``a`` of faults and their healthy windows score
    as the history's do, its expectation is ``a * AUROC + (1 - a) / 2``, the AUROC being the
    model's true one, healthy against faulty (the positive-unlabelled identity: Jain, White
    and Radivojac, AAAI 2017; docs/model.md section 24): one ``a`` for every model of a
    machine, so it ranks the models as their true AUROC does, without a fault's label. NaN
    where either side is empty."""
    h = fault_score(proba_history, healthy)
    t = fault_score(proba_target, healthy)
    if not (h.size and t.size):
        return float("nan")
    r = rankdata(np.r_[h, t])  # Mann-Whitney: average ranks count a tie half
    return float((r[h.size:].sum() - t.size * (t.size + 1) / 2) / (h.size * t.size))


def apply_offsets(proba: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """The probabilities re-weighted by ``exp(offsets)`` and renormalised: their argmax is
    ``argmax(log p + offsets)``."""
    logp = np.log(np.maximum(np.asarray(proba, dtype=np.float64), LOG_FLOOR)) + offsets
    w = np.exp(logp - logp.max(axis=1, keepdims=True))
    return w / w.sum(axis=1, keepdims=True)


def em_priors(proba: np.ndarray, train_priors: np.ndarray, tol: float = 1e-8,
              max_iter: int = 1000) -> tuple[np.ndarray, np.ndarray, int]:
    """Saerens et al.'s EM on the unlabelled target posteriors ``proba`` ``(n, K)``: the
    adjusted posteriors, the estimated target priors and the iterations taken. A class
    absent from training (prior 0) stays at 0."""
    p = np.asarray(proba, dtype=np.float64)
    ps = np.asarray(train_priors, dtype=np.float64)
    live = ps > 0
    ratio_base = np.where(live, 1.0 / np.where(live, ps, 1.0), 0.0)
    pt = ps.copy()
    for it in range(1, max_iter + 1):
        w = p * (pt * ratio_base)[None, :]
        adj = w / np.maximum(w.sum(axis=1, keepdims=True), 1e-300)
        new = adj.mean(axis=0)
        if np.max(np.abs(new - pt)) < tol:
            return adj, new, it
        pt = new
    return adj, pt, max_iter


def corrections(y_test: np.ndarray, proba_test: np.ndarray, proba_val: np.ndarray | None,
                y_val: np.ndarray | None, train_priors: np.ndarray,
                history: tuple[np.ndarray, int, float] | None = None) -> dict:
    """Each correction's balanced accuracy on the real windows (``y_test``: their labels,
    used only to score), with what it estimated; the probabilities are full (every class of
    the task, in index order). ``val_offsets`` needs the validation predictions of every
    trained class (else its score is None, with a note). ``train_priors``: the class shares
    the model's posteriors assume (uniform for a model trained with balanced class weights).
    EM on hard (0/1) posteriors runs to a corner of the simplex: such a model's prior estimate
    says little, and its score under it is reported as it falls. ``history``: the model's
    probabilities on the target's healthy history windows, the healthy class's index and the
    percentile (``history_offsets``), and optionally a fourth, the probabilities on the
    machine's unlabelled windows (``Sim2RealStep.unlabelled``: chosen by no label); without
    it, no ``history`` entry. The entry's ``auroc_against_target`` (``history_auroc``) reads
    the history and those windows, never ``y_test`` nor the test windows (None without
    them); ``auroc_windows`` says how many."""
    out = {}
    trained = set(np.flatnonzero(np.asarray(train_priors) > 0))
    if proba_val is None or not len(proba_val):
        out["val_offsets"] = {"balanced_accuracy": None, "note": "no validation windows"}
    elif not trained <= set(np.asarray(y_val).tolist()):
        # balanced accuracy over the classes present would push every window to them
        out["val_offsets"] = {"balanced_accuracy": None,
                              "note": "a trained class is missing from validation"}
    else:
        b = fit_offsets(proba_val, y_val)
        pred = np.argmax(apply_offsets(proba_test, b), axis=1)
        out["val_offsets"] = {"balanced_accuracy": balanced_accuracy(y_test, pred),
                              "offsets": [float(v) for v in b],
                              "validation_balanced_accuracy": balanced_accuracy(
                                  y_val, np.argmax(apply_offsets(proba_val, b), axis=1))}
    adj, priors, its = em_priors(proba_test, train_priors)
    out["em_prior"] = {"balanced_accuracy": balanced_accuracy(y_test, np.argmax(adj, axis=1)),
                       "priors": [float(v) for v in priors], "iterations": int(its)}
    if history is not None:
        proba_h, healthy, pct, *more = history
        # the machine's unlabelled windows the figure reads (never the scored ones: which
        # windows a task scores is chosen by their labels); none given, no figure
        proba_u = more[0] if more else None
        auc = None if proba_u is None else history_auroc(proba_h, proba_u, healthy)
        b = history_offsets(proba_h, healthy, pct)
        out["history"] = {
            "balanced_accuracy": balanced_accuracy(
                y_test, np.argmax(apply_offsets(proba_test, b), axis=1)),
            "offsets": [float(v) for v in b], "percentile": float(pct),
            "history_windows": int(len(proba_h)),
            "history_called_healthy": float(np.mean(
                np.argmax(apply_offsets(proba_h, b), axis=1) == healthy)),
            # the history against the machine's unlabelled windows: the history pick's
            "auroc_against_target": auc if auc is not None and np.isfinite(auc) else None,
            "auroc_windows": 0 if proba_u is None else int(len(proba_u))}
    return out
