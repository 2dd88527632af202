"""The leaderboard: results JSONs -> mean +- std over seeds, ranked per task and split.

``build(results_dir)`` refuses results from different datasets (by dataset hash), writes
``leaderboard.md`` and ``leaderboard.csv`` beside them, ``runs.csv`` (one row per result), and
the plots: the confusion matrices of the size and diagnose tasks, and accuracy against SNR for
every model.
"""

from __future__ import annotations

import csv
import glob
import math
import os
from collections import defaultdict

import numpy as np

from brsbench.errors import UserError

from .record import PHASES, ResultRecord
from .sim2real import MARGIN
from .tasks import PRIMARY, bootstrap_metrics

METRICS = {"detect": ("accuracy", "macro_f1", "auroc"), "size": ("accuracy", "macro_f1", "mae_mm"),
           "diagnose": ("accuracy", "macro_f1", "balanced_accuracy")}
#: the tasks whose results carry a confusion matrix, plotted per split
CONFUSION_TASKS = ("size", "diagnose")
WDCNN_SNRS = (-4, -2, 0, 2, 4, 6, 8, 10)  # the WDCNN noise protocol, dB


#: the label-free corrections of a sim-to-real score (``brsbench.models.sim2real``); the
#: last only where the run held out a healthy history (``split.history_recordings``)
CORRECTIONS = ("val_offsets", "em_prior", "history")
#: each correction's name in a table's words
CORRECTION_NAMES = {"val_offsets": "val offsets", "em_prior": "EM prior",
                    "history": "history threshold"}


def shown_corrections(rows: list[dict]) -> tuple[str, ...]:
    """The corrections a table of ``rows`` shows: val offsets and EM prior always (a board
    that predates them reads "-"), the history threshold where some row has its score."""
    return tuple(c for c in CORRECTIONS if c != "history" or any(
        isinstance(r.get(f"corrected_{c}"), float) and math.isfinite(r[f"corrected_{c}"])
        for r in rows))


class MixedDatasetsError(UserError):
    """Results of different datasets cannot share a leaderboard."""


def load_results(results_dir: str) -> list[dict]:
    paths = sorted(glob.glob(os.path.join(results_dir, "*", "*", "*", "seed*.json")))
    if not paths:
        raise FileNotFoundError(f"no results under {results_dir!r} (expected "
                                "<task>/<split>/<model>/seed<k>.json); run brsbench-bench first")
    records = []
    for p in paths:
        rec = read_record(p)
        rec["_path"] = p
        records.append(rec)
    hashes = defaultdict(list)
    for r, p in zip(records, paths):
        hashes[r["dataset"]["dataset_hash"]].append(p)
    if len(hashes) > 1:
        desc = "; ".join(f"{h}: {len(v)} results, e.g. {v[0]}" for h, v in hashes.items())
        raise MixedDatasetsError(f"{results_dir!r} mixes results from {len(hashes)} datasets "
                                 f"({desc}); keep each dataset's results in their own directory")
    return records


def read_record(path: str) -> dict:
    """One results JSON, checked for the fields the board reads by building its
    :class:`~brsbench.models.record.ResultRecord` (an error names the file and the field, never
    a traceback); the board works on its JSON form, the keys it always had."""
    return ResultRecord.read(path).to_dict()


def test_set_of(r: dict) -> tuple:
    """What a result was scored on: the rows' hash, and for sim-to-real the real dataset."""
    real = r.get("test_dataset") or {}
    return (r.get("test_rows_hash"), real.get("dataset_hash"), real.get("content_hash"))


def _check_one_test_set(key: tuple, rs: list[dict]) -> None:
    """The seeds of one (task, split, model) averaged into one entry must have been scored on
    one test set: a sim-to-real model's seeds on two real sets are two results, not one."""
    sets = defaultdict(list)
    for r in rs:
        sets[test_set_of(r)].append(r.get("_path", f"seed {r.get('seed')}"))
    if len(sets) > 1:
        desc = "; ".join(f"{v[0]}" + (f" (+{len(v) - 1})" if len(v) > 1 else "")
                         for v in sets.values())
        raise MixedDatasetsError(
            f"{'/'.join(key)}: the seeds were scored on {len(sets)} different test sets "
            f"({desc}); keep each test set's results in their own results directory")


def target_of(r: dict) -> tuple:
    """What a sim-to-real result's adapting model saw: the part (records before the option:
    the test windows), for ``dir`` the other import's content hash, and the scope (``import``:
    of every window of the test import; None, a record from before, of the windows its task
    scored)."""
    s2r = r.get("sim2real") or {}
    return (s2r.get("target_part") or "test", (s2r.get("target") or {}).get("content_hash"),
            s2r.get("target_scope"))


def _check_one_target(key: tuple, rs: list[dict]) -> None:
    """The seeds averaged into one entry adapted to one target: seeds that saw the test
    windows and seeds that saw another import (or two imports) are different results."""
    seen = defaultdict(list)
    for r in rs:
        if r.get("sim2real") is not None:
            seen[target_of(r)].append(r.get("_path", f"seed {r.get('seed')}"))
    if len(seen) > 1:
        desc = "; ".join(f"{part}{'' if h is None else ' ' + h}"
                         f"{' of the whole import' if scope else ''}: {v[0]}"
                         + (f" (+{len(v) - 1})" if len(v) > 1 else "")
                         for (part, h, scope), v in seen.items())
        same_part = len({(part, h) for part, h, _ in seen}) == 1
        raise MixedDatasetsError(
            f"{'/'.join(key)}: the seeds adapted to {len(seen)} different targets ({desc}); "
            + ("rerun the older seeds: before 0db16a2 an adapter saw only the windows its "
               "task scores, which the real labels chose" if same_part else
               "keep each split.target_part's (and each split.target_dir's) results in their "
               "own results directory"))


def _check_one_validation(key: tuple, rs: list[dict]) -> None:
    """The seeds of an adapting model averaged into one entry were validated alike: a seed
    validated by a copy adapted to the validation windows (``split.validate_adapted``) and
    one read through the model adapted to the real target are different measures."""
    seen = defaultdict(list)
    for r in rs:
        s2r = r.get("sim2real") or {}
        v = s2r.get("validation")
        if isinstance(v, dict):
            # which windows the copy adapted to and scored (records of f26f4b6 say no part:
            # theirs adapted to every validation window, as the test part's does)
            part = (v.get("adapted_part") or ("test" if (s2r.get("target_part") or "test")
                                              == "test" else "every window"))
            how = part if v.get("adapted") is True else None
            seen[how].append(r.get("_path", f"seed {r.get('seed')}"))
    if len(seen) > 1:
        desc = "; ".join(("through the model adapted to the real target" if how is None else
                          f"adapted to validation windows ({how})") + f": {v[0]}"
                         for how, v in seen.items())
        raise MixedDatasetsError(
            f"{'/'.join(key)}: the seeds were validated {len(seen)} ways ({desc}); rerun the "
            "older seeds (split.validate_adapted=true, the default), or keep "
            "split.validate_adapted=false's results in their own results directory")


def history_of(r: dict) -> tuple | None:
    """The healthy history a sim-to-real result held out (how it was named, the recordings,
    the share, the dataset's content), or None."""
    h = (r.get("sim2real") or {}).get("history")
    if h is None:
        return None
    return (h.get("named_by", "background_dir"), tuple(h.get("recordings") or ()),
            h.get("fraction"), h.get("content_hash"))


def _check_one_history(records: list[dict]) -> None:
    """The sim-to-real results of one board held out one healthy history, or none: a run
    without it tested on windows that another tested without (the history's), and the
    one-class controls and the history threshold of a board speak of one history."""
    seen = defaultdict(list)
    for r in records:
        if r.get("sim2real") is not None:
            seen[history_of(r)].append(r.get("_path", f"seed {r.get('seed')}"))
    if len(seen) > 1:
        desc = "; ".join(("no history" if h is None else f"{h[0]} {list(h[1])} at {h[2]}")
                         + f": {v[0]}" + (f" (+{len(v) - 1})" if len(v) > 1 else "")
                         for h, v in seen.items())
        raise MixedDatasetsError(
            f"the sim-to-real results hold out {len(seen)} different healthy histories "
            f"({desc}); keep each split.history_recordings' (and each background_dir's) "
            "results in their own results directory")


def _mean_std(values):
    v = np.array([x for x in values if x is not None and not (isinstance(x, float)
                                                              and math.isnan(x))], float)
    if v.size == 0:
        return math.nan, math.nan
    return float(v.mean()), float(v.std(ddof=1)) if v.size > 1 else math.nan  # one seed: no spread


def _beats_corrected(s2r: list[dict], c: str) -> bool | None:
    """Whether the model under correction ``c`` beats every control by the margin in every
    seed, each control read at the better of its two scores, as it stands and under ``c``
    (a correction that lowers a control must not make it easier to beat; the one-class
    controls of a history as they are); None where a record lacks what it takes (a record
    before the controls were corrected, or a correction with no score)."""
    verdicts = []
    for x in s2r:
        model = x.get("corrected", {}).get(c, {}).get("balanced_accuracy")
        corrected = x.get("controls_corrected") or {}
        ctl = [(by.get(c, {}).get("balanced_accuracy"),
                x["controls"].get(k, {}).get("balanced_accuracy")) for k, by in corrected.items()]
        if model is None or not corrected or any(None in pair for pair in ctl):
            return None
        best = [max(pair) for pair in ctl]
        best += [x["controls"][k]["balanced_accuracy"] for k in ONE_CLASS if k in x["controls"]]
        verdicts.append(model > max(best) + x.get("margin", MARGIN))
    return all(verdicts) if verdicts else None


def _closest_control(s2r: list[dict], c: str) -> tuple[str, float, int] | None:
    """The control that stands nearest the model under correction ``c`` at the seed where
    one stands nearest (each control at the better of its two readings, the one-class ones
    as they are, as ``_beats_corrected`` reads them): its name, its score and the seed's
    place among the records; None where a record lacks what it takes."""
    near = None
    for i, x in enumerate(s2r):
        model = x.get("corrected", {}).get(c, {}).get("balanced_accuracy")
        corrected = x.get("controls_corrected") or {}
        pairs = {k: (by.get(c, {}).get("balanced_accuracy"),
                     x["controls"].get(k, {}).get("balanced_accuracy"))
                 for k, by in corrected.items()}
        if model is None or not corrected or any(None in p for p in pairs.values()):
            return None  # where _beats_corrected says nothing, nor does this
        scores = {k: max(p) for k, p in pairs.items()}
        scores.update({k: x["controls"][k]["balanced_accuracy"] for k in ONE_CLASS
                       if k in x["controls"]})
        k = max(scores, key=scores.get)
        if near is None or model - scores[k] < near[0]:
            near = (model - scores[k], k, scores[k], i)
    return None if near is None else near[1:]


def _f1_aim(s2r: list[dict]) -> bool | None:
    """The size aim, in its own measure: whether the model's macro-F1 reaches 0.5 and beats
    its placebo's by the margin at every seed; False where a seed does not, else None where a
    seed's record lacks either (a record from before the placebo's macro-F1 was kept, a model
    with no placebo)."""
    verdicts = []
    for x in s2r:
        model = x.get("model", {}).get("macro_f1")
        placebo = x.get("controls", {}).get("placebo", {}).get("macro_f1")
        verdicts.append(None if model is None or placebo is None else
                        model >= F1_AIM and model > placebo + x.get("margin", MARGIN))
    if False in verdicts:  # a seed that says no says it for the entry
        return False
    return None if not verdicts or None in verdicts else True


def aggregate(records: list[dict]) -> list[dict]:
    """One row per (task, split, model): mean and std over seeds of every metric, ranked."""
    _check_one_history(records)
    groups = defaultdict(list)
    for r in records:
        groups[(r["task"], r["split"], r["model"])].append(r)
    rows = []
    for (task, split, model), rs in groups.items():
        _check_one_test_set((task, split, model), rs)
        _check_one_target((task, split, model), rs)
        _check_one_validation((task, split, model), rs)
        row = {"task": task, "split": split, "model": model, "seeds": len(rs),
               "seed_list": sorted(r["seed"] for r in rs)}
        for m in METRICS[task]:
            row[m], row[m + "_std"] = _mean_std(r["metrics"].get(m) for r in rs)
        row["train_seconds"], _ = _mean_std(r.get("train_seconds") for r in rs)
        row["inference_windows_per_second"], _ = _mean_std(
            r.get("inference_windows_per_second") for r in rs)
        row["train_windows_per_second"], _ = _mean_std(
            r.get("train_windows_per_second") for r in rs)
        row["n_params"] = rs[0].get("n_params")
        row["n_classes"] = len(rs[0].get("class_names") or [])
        # the training windows the model saw, and of how many when subsampled
        row["n_train"] = rs[0].get("n_train")
        row["n_train_of"] = (rs[0].get("train_subsample") or {}).get("of")
        if split == "sim2real":
            _sim2real_row(row, rs)
        rows.append(row)
    rows.sort(key=lambda r: (r["task"], r["split"], -r[_rank_metric(r)]))
    rank = defaultdict(int)
    for r in rows:
        rank[(r["task"], r["split"])] += 1
        r["rank"] = rank[(r["task"], r["split"])]
    _compare_to_best(rows, groups)
    return rows


def _draws(rs: list[dict], metric: str) -> np.ndarray | None:
    """The bootstrap distribution (over test simulations, the same draws for every model of a
    test set) of a model's metric averaged over its seeds; None without saved predictions."""
    import pyarrow.parquet as pq

    per_seed = []
    for r in rs:
        if "predictions" not in r:
            return None
        path = os.path.join(os.path.dirname(r["_path"]), r["predictions"])
        if not os.path.exists(path):
            return None
        t = pq.read_table(path).to_pydict()
        names = r["class_names"]
        proba = np.stack([t[f"p_{n}"] for n in names], axis=1)
        per_seed.append(bootstrap_metrics(np.asarray(t["sim_id"]), np.asarray(t["y_true"]),
                                          proba.argmax(axis=1), len(names))[metric])
    return np.mean(per_seed, axis=0)


def _compare_to_best(rows: list[dict], groups: dict) -> None:
    """Per task and split: each entry's 95 % interval (bootstrap over test simulations), and
    whether a paired bootstrap can tell it from the best entry's (the difference's interval
    excludes 0). Entries scored on other test rows than the best (results of older runs)
    are not compared."""
    for key in {(r["task"], r["split"]) for r in rows}:
        mine = [r for r in rows if (r["task"], r["split"]) == key]
        metric = "balanced_accuracy" if key[1] == "sim2real" else PRIMARY
        dist = {r["model"]: _draws(groups[(*key, r["model"])], metric) for r in mine}
        hashes = {r["model"]: {x.get("test_rows_hash") for x in groups[(*key, r["model"])]}
                  for r in mine}
        best = next(r for r in mine if r["rank"] == 1)
        for r in mine:
            d = dist[r["model"]]
            r["ci_lo"], r["ci_hi"] = ((float(np.percentile(d, 2.5)), float(np.percentile(d, 97.5)))
                                      if d is not None else (math.nan, math.nan))
            comparable = (d is not None and dist[best["model"]] is not None
                          and len(hashes[r["model"]] | hashes[best["model"]]) == 1
                          and None not in hashes[r["model"]])
            if r is best or not comparable:
                r["tied_with_best"] = r is best
                continue
            diff = d - dist[best["model"]]
            r["diff_lo"], r["diff_hi"] = float(np.percentile(diff, 2.5)), float(
                np.percentile(diff, 97.5))
            r["tied_with_best"] = bool(r["diff_lo"] <= 0.0 <= r["diff_hi"])


def _rank_metric(row: dict) -> str:
    """sim2real ranks by balanced accuracy on the real windows (a few healthy recordings
    against many faulty ones: macro-F1 and accuracy flatter the majority); the rest by
    macro-F1."""
    return "real_balanced_accuracy" if row["split"] == "sim2real" else PRIMARY


#: the controls of a sim-to-real result, in the board's order
CONTROLS = ("rms", "kurtosis", "placebo")
#: the controls by name in a sentence
CONTROL_NAMES = {"rms": "the RMS control", "kurtosis": "the kurtosis control",
                 "placebo": "its placebo", "history_rms": "the history's RMS alarm",
                 "history_kurtosis": "the history's kurtosis alarm",
                 "history_iforest": "the history's IsolationForest"}
#: the one-class controls of a training set built on the target's healthy history
#: (``brsbench.models.history``), shown as rows of their own, with what they are
ONE_CLASS = {"history_rms": "RMS above the history's 99th percentile",
             "history_kurtosis": "kurtosis above the history's 99th percentile",
             "history_iforest": "IsolationForest on the features, fitted on the history"}


def _sim2real_row(row: dict, rs: list[dict]) -> None:
    """Mean and std over seeds of the real-data figures, the controls and the votes; whether
    the model beats its controls at every seed."""
    s2r = [r["sim2real"] for r in rs]
    row["test_dataset"] = rs[0]["test_dataset"]["name"]
    row["test_dataset_hash"] = rs[0]["test_dataset"].get("dataset_hash")
    # the test set's recordings by class, as the interval's width depends on the fewest
    counts: dict = defaultdict(int)
    for rec in s2r[0].get("per_recording", {}).get("recordings", []):
        counts[rec.get("true") or "unknown"] += 1
    row["test_recordings"] = ", ".join(f"{n} {c}" for c, n in sorted(counts.items()))
    row["normalize"] = rs[0].get("normalize", "none")
    for key in ("balanced_accuracy", "auroc"):
        row[f"real_{key}"], row[f"real_{key}_std"] = _mean_std(x["model"].get(key) for x in s2r)
    for c in CONTROLS:
        row[f"control_{c}"], _ = _mean_std(x["controls"].get(c, {}).get("balanced_accuracy")
                                           for x in s2r)
        # macro-F1, the size aim's measure (records before it have none: NaN)
        row[f"control_{c}_macro_f1"], _ = _mean_std(
            x["controls"].get(c, {}).get("macro_f1") for x in s2r)
    row["vote_balanced_accuracy"], _ = _mean_std(
        x["per_recording"].get("vote_balanced_accuracy") for x in s2r)
    row["beats_controls"] = all(x["beats_controls"] for x in s2r)
    row["size_aim_macro_f1"] = _f1_aim(s2r)
    # what a user without real labels reads (the validation score) and the real score under
    # each label-free correction (records before them have neither: NaN)
    schemes = {x.get("validation", {}).get("scheme") for x in s2r} - {None}
    row["validation_scheme"] = ", ".join(sorted(schemes)) or "-"
    row["validation_balanced_accuracy"], row["validation_balanced_accuracy_std"] = _mean_std(
        x.get("validation", {}).get("balanced_accuracy") for x in s2r)
    # an adapting model validated as it is used, adapted to validation windows (True), or
    # read through its adaptation to the real target (False); None: a model that does not
    # adapt, or records from before the option (_check_one_validation: never mixed)
    flags = {x.get("validation", {}).get("adapted") for x in s2r}
    row["validation_adapted"] = (True if flags == {True} else
                                 False if False in flags else None)
    row["validation_adapted_part"] = s2r[0].get("validation", {}).get("adapted_part")
    for c in CORRECTIONS:
        row[f"corrected_{c}"], _ = _mean_std(
            x.get("corrected", {}).get(c, {}).get("balanced_accuracy") for x in s2r)
        # the controls under the same correction, and whether the corrected model beats them
        # (with the one-class controls of a history, which read no simulation, as they are)
        for name in CONTROLS:
            row[f"control_{name}_{c}"], _ = _mean_std(
                x.get("controls_corrected", {}).get(name, {}).get(c, {}).get("balanced_accuracy")
                for x in s2r)
        row[f"beats_controls_{c}"] = _beats_corrected(s2r, c)
    near = _closest_control(s2r, "history")  # the history pick's sentence names it
    if near is not None:
        row["closest_control_history"], row["closest_control_history_score"] = near[:2]
        row["closest_control_history_seed"] = rs[near[2]]["seed"]
    for name in CONTROLS:  # each control's own history's AUROC (every seed's, or NaN)
        aucs = [x.get("controls_corrected", {}).get(name, {}).get("history", {}).get(
            "auroc_against_target") for x in s2r]
        row[f"control_{name}_history_auroc"] = (_mean_std(aucs)[0] if all(
            _finite(a) for a in aucs) else math.nan)
    # the history's AUROC against the machine's other windows, the history pick's reading:
    # every seed's, on one count of windows (NaN: no named history, a seed without it, or
    # records from before a2493a5, whose figure read the task's windows and says no count)
    hs = [x.get("corrected", {}).get("history", {}) for x in s2r]
    aucs = [h.get("auroc_against_target") for h in hs]
    counts = {h.get("auroc_windows") for h in hs}
    row["history_auroc"], row["history_auroc_std"] = (
        _mean_std(aucs) if all(_finite(a) for a in aucs) and len(counts) == 1
        and _finite(next(iter(counts))) and next(iter(counts)) > 0 else (math.nan, math.nan))
    # which real windows a model that adapts saw, one for every seed (_check_one_target)
    row["target_part"], _, row["target_scope"] = target_of(rs[0])
    target = s2r[0].get("target")
    if target is not None:
        row["target_dataset"], row["target_rows"] = target["name"], target["rows"]
        row["target_content_hash"] = target["content_hash"]
        row["target_files_shared_with_test"] = target["files_shared_with_test"]
        row["target_same_as_test"] = bool(target.get("same_as_test", False))
    if any("history" in x for x in s2r):
        h = next(x["history"] for x in s2r if "history" in x)
        row["history_test_windows_dropped"] = h["test_windows_dropped"]
        row["history_named_by"] = h.get("named_by", "background_dir")
        row["history_recordings"] = " ".join(str(r) for r in h.get("recordings", []))
        row["history_fraction"] = h.get("fraction")
        for c in ONE_CLASS:
            for key, col in (("balanced_accuracy", f"control_{c}"),
                             ("auroc", f"control_{c}_auroc")):
                row[col], _ = _mean_std(x["controls"].get(c, {}).get(key) for x in s2r)


def format_mean_std(mean, std, digits=3) -> str:
    """``0.876 ± 0.012``; the mean alone without a spread (one seed); ``-`` without a mean."""
    if mean is None or (isinstance(mean, float) and math.isnan(mean)):
        return "-"
    if std is None or math.isnan(std):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ± {std:.{digits}f}"


def read_board(path: str) -> list[dict]:
    """The rows of a ``leaderboard.csv``, typed back (numbers, booleans, lists)."""
    def typed(v: str):
        if v in ("True", "False"):
            return v == "True"
        if v == "":
            return math.nan
        try:
            return int(v) if v.lstrip("-").isdigit() else float(v)
        except ValueError:
            return v

    with open(path, newline="") as fh:
        return [{k: typed(v) for k, v in row.items()} for row in csv.DictReader(fh)]


def summary_matrix(rows: list[dict], intervals: bool = False) -> list[str]:
    """The ranking metric (macro-F1, mean ± std over seeds): a row per model, a column per
    task and split; with ``intervals``, each entry's 95 % interval after it."""
    cols = sorted({(r["task"], r["split"]) for r in rows})
    models = sorted({r["model"] for r in rows},
                    key=lambda m: (-np.nanmean([r[PRIMARY] for r in rows if r["model"] == m]),
                                   m))  # ties by name: one order whatever the hash seed
    cell = {(r["model"], r["task"], r["split"]): r for r in rows}
    single = single_class_columns(rows)  # no best to bold there
    lines = ["| model | " + " | ".join(f"{t} / {s}" for t, s in cols) + " |",
             "|---|" + "---|" * len(cols)]
    for m in models:
        cells = []
        for t, s in cols:
            r = cell.get((m, t, s))
            if r is None:
                cells.append("-")
                continue
            key = _rank_metric(r)
            text = format_mean_std(r[key], r[key + "_std"], 2)
            if intervals and not math.isnan(r.get("ci_lo", math.nan)):
                text += " " + _interval(r)
            if s == "sim2real" and not r["beats_controls"]:
                text += " (not above its controls)"
            cells.append(f"**{text}**" if r.get("tied_with_best") and (t, s) not in single
                         else text)
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    return lines


def to_markdown(rows: list[dict], dataset: dict) -> str:
    lines = [f"# Leaderboard: dataset `{dataset['name']}` ({dataset['dataset_hash']}, "
             f"{dataset['rows']} windows)", "",
             "Mean ± standard deviation over seeds, on the test part of each split; ranked by "
             "macro-F1 (sim2real: by balanced accuracy on the real windows).", "",
             "## Macro-F1 by model and split (sim2real: real balanced accuracy)", "",
             "Bold: the best entry of each column and every entry a paired bootstrap over the "
             "test simulations (95 %, the same draws for every model) cannot tell from it"
             + (" (none in a sim2real column scored on real windows of one class)"
                if single_class_columns(rows) else "") + ".", "",
             *summary_matrix(rows), ""]
    for task in sorted({r["task"] for r in rows}):
        ms = METRICS[task]
        for split in sorted({r["split"] for r in rows if r["task"] == task}):
            if split == "sim2real":
                lines += sim2real_table(rows, task)
                continue
            lines += [f"## {task} / {split}", "",
                      "| rank | model | " + " | ".join(ms) + " | macro-F1 95 % interval | "
                      "against the best | seeds | training windows | train s | "
                      "inference windows/s |",
                      "|---|---|" + "---|" * len(ms) + "---|---|---|---|---|---|"]
            for r in rows:
                if r["task"] == task and r["split"] == split:
                    cells = [format_mean_std(r[m], r[m + "_std"]) for m in ms]
                    lines.append(f"| {r['rank']} | {r['model']} | " + " | ".join(cells) +
                                 f" | {_interval(r)} | {_versus(r)} | {r['seeds']} | "
                                 f"{_trained_on(r)} | {r['train_seconds']:.1f} | "
                                 f"{r['inference_windows_per_second']:,.0f} |")
            lines.append("")
    return "\n".join(lines)


def _trained_on(r: dict) -> str:
    """``129,600``, or ``10,000 of 129,600`` for a model trained on a subsample."""
    n, of = r.get("n_train"), r.get("n_train_of")
    if n is None:
        return "-"
    return f"{n:,} of {of:,}" if of else f"{n:,}"


def _interval(r: dict) -> str:
    return "-" if math.isnan(r.get("ci_lo", math.nan)) else f"[{r['ci_lo']:.2f}, {r['ci_hi']:.2f}]"


def _versus(r: dict) -> str:
    """The paired difference to the best entry: its interval, and whether it is a tie."""
    if r["rank"] == 1:
        return "best"
    if "diff_lo" not in r:
        return "-"
    verdict = "not distinguishable" if r["tied_with_best"] else "worse"
    return f"{verdict} [{r['diff_lo']:+.2f}, {r['diff_hi']:+.2f}]"


def _recordings_phrase(rs: list[dict]) -> str:
    """``4 healthy and 40 faulty recordings here``, from the rows' test recordings by class."""
    sets = sorted({r.get("test_recordings") or "" for r in rs} - {""})
    if not sets:
        return "its recordings"
    return "; ".join(sets) + (" recordings here" if len(sets) == 1 else
                              " recordings, by model")


def single_class_test(rs: list[dict]) -> bool:
    """Whether every row was scored on real windows of one class alone (a healthy history and
    no labelled fault, say): there a model's balanced accuracy is the share of them it calls
    that class, and no real best can be named."""
    def classes(r):  # "15 healthy" or "1 healthy, 19 defective": the recordings by class
        said = r.get("test_recordings")
        if not isinstance(said, str) or not said:  # a record without its recordings
            return None
        return {part.split(" ", 1)[-1] for part in said.split(", ")} - {"unknown"}

    said = [classes(r) for r in rs]
    return bool(said) and all(c is not None and len(c) == 1 for c in said)


def single_class_columns(rows: list[dict]) -> set[tuple[str, str]]:
    """The (task, split) columns of a board whose sim-to-real rows were all scored on real
    windows of one class (``single_class_test``)."""
    keys = {(r["task"], r["split"]) for r in rows if r["split"] == "sim2real"}
    return {k for k in keys
            if single_class_test([r for r in rows if (r["task"], r["split"]) == k])}


#: the caption's word on a board scored on one class
SINGLE_CLASS_PHRASE = ("The real windows scored here hold one class: a model's balanced "
                       "accuracy on them is the share it calls that class (on healthy windows, "
                       "one less its false-alarm rate), the ranking says only that, and no real "
                       "best is named; choose by the picks, which read no real label (the "
                       "history's where the machine's unlabelled windows may hold a fault: "
                       "against healthy windows alone its figure sits near 0.5). ")


def _tied_best(rs: list[dict]) -> list[dict]:
    """The rows of the highest validation balanced accuracy (by model name; a row without
    one is left out), or none where the rows were validated by different schemes."""
    scored = [r for r in rs if not math.isnan(r.get("validation_balanced_accuracy", math.nan))]
    if not scored or len({r.get("validation_scheme") for r in scored}) != 1:
        return []
    top = max(r["validation_balanced_accuracy"] for r in scored)
    return sorted((r for r in scored if r["validation_balanced_accuracy"] == top),
                  key=lambda r: r["model"])


def pick(rs: list[dict]) -> dict | None:
    """The model the board tells a user to pick, reading no real label: the highest
    validation balanced accuracy (mean over seeds; on the rig-shift validation windows by
    default); of tied ones, the first by name (never by a real score). None without
    validation scores (records from before them) or with rows of different schemes."""
    tied = _tied_best(rs)
    return tied[0] if tied else None


def pick_summary(rs: list[dict]) -> str:
    """One sentence: the rule's pick, its real score, and the real best beside it."""
    tied = _tied_best(rs)
    if not tied:
        return ""
    chosen = tied[0]
    best = max(rs, key=lambda r: r["real_balanced_accuracy"])
    gap = best["real_balanced_accuracy"] - chosen["real_balanced_accuracy"]
    ties = (f" (tied on validation with {', '.join(r['model'] for r in tied[1:])}: the first "
            "by name)" if len(tied) > 1 else "")
    return (f"The rule's pick (the highest {chosen['validation_scheme']} validation balanced "
            f"accuracy, {chosen['validation_balanced_accuracy']:.2f}; no real label read): "
            f"**{chosen['model']}**{ties}, real {chosen['real_balanced_accuracy']:.2f}"
            + (" on windows of one class (no real best is named)." if single_class_test(rs) else
               " — the real best." if gap <= 0 else
               f"; the real best is {best['model']} at {best['real_balanced_accuracy']:.2f} "
               f"({gap:.2f} above the pick)."))


#: the tasks the history's pick is made for: its AUROC reads healthy against the rest, which
#: is detection (a diagnosis or a size among the faults it cannot see)
HISTORY_PICK_TASKS = ("detect",)


def history_pick(rs: list[dict]) -> dict | None:
    """The detector the board tells a user with a healthy history to pick, reading no label
    of the windows it is scored on: the highest AUROC of the history against the machine's
    other windows (``history_auroc``, mean over seeds; ``brsbench.models.sim2real.
    history_auroc``), its decision at the history threshold; of tied ones, the first by
    name. None off ``HISTORY_PICK_TASKS`` or where no row has the figure (no named history,
    or records from before it)."""
    scored = [r for r in rs if r.get("task") in HISTORY_PICK_TASKS
              and _finite(r.get("history_auroc"))]
    if not scored:
        return None
    top = max(r["history_auroc"] for r in scored)
    return min((r for r in scored if r["history_auroc"] == top), key=lambda r: r["model"])


def _spearman(a, b) -> float:
    from scipy.stats import spearmanr

    return float(spearmanr(a, b).statistic) if len(a) > 2 else math.nan


def history_pick_summary(rs: list[dict]) -> str:
    """One sentence: the history's pick, its real score under the history threshold and
    whether it beats every control corrected alike (the one-class controls among them), the
    real best under that threshold beside it, and how the history's AUROC ranks the models
    against their real AUROC (a report: the pick reads none of it)."""
    chosen = history_pick(rs)
    if chosen is None:
        return ""
    real = [r for r in rs if _finite(r.get("corrected_history"))]
    best = max(real, key=lambda r: (r["corrected_history"], r["model"] == chosen["model"]))
    gap = best["corrected_history"] - chosen["corrected_history"]
    ranked = [r for r in rs if _finite(r.get("history_auroc")) and _finite(r.get("real_auroc"))]
    rho = _spearman([r["history_auroc"] for r in ranked], [r["real_auroc"] for r in ranked])
    # the control that stands nearest it, at the seed where one stands nearest (each at the
    # better of its two readings, the one-class ones as they are), as _beats_corrected reads
    top = chosen.get("closest_control_history")
    highest = (f" (the control nearest it: {CONTROL_NAMES.get(top, top)}, "
               f"{chosen['closest_control_history_score']:.2f} at seed "
               f"{chosen['closest_control_history_seed']:g})"
               if isinstance(top, str) and _finite(chosen.get("closest_control_history_score"))
               and _finite(chosen.get("closest_control_history_seed")) else "")
    said = chosen.get("beats_controls_history")  # a board read back from CSV: NaN for None
    verdict = {True: "beating every control corrected alike by the margin, the one-class ones "
                     "among them",
               False: "not beating every control corrected alike by the margin at every seed",
               None: "its controls corrected alike not on record"}[
                   said if isinstance(said, bool) else None] + highest
    # the controls' own figures: a control that parts the history from the rest as well
    # says the figure ranks alarms, not what the model reads
    figs = [f"{CONTROL_NAMES[k]} {chosen[f'control_{k}_history_auroc']:.3f}" for k in CONTROLS
            if _finite(chosen.get(f"control_{k}_history_auroc"))]
    figs = f" The controls' figures beside it: {', '.join(figs)}." if figs else ""
    return (f"The history's pick (the highest AUROC of the healthy history against the "
            f"machine's other windows, {chosen['history_auroc']:.3f}, no label read; its "
            f"decision at the history threshold): **{chosen['model']}**, real "
            f"{chosen['corrected_history']:.2f} under the history threshold ("
            f"{chosen['real_balanced_accuracy']:.2f} as it stands), {verdict}"
            + (", on windows of one class (no real best is named)" if single_class_test(rs) else
               " — the real best under it" if gap <= 0 else
               f"; the real best under it is {best['model']} at "
               f"{best['corrected_history']:.2f} ({gap:.2f} above the pick)")
            + "." + figs
            + (f" The history's AUROC ranks the {len(ranked)} models against their real AUROC "
               f"with Spearman's {rho:.2f}." if _finite(rho) else ""))


def target_phrase(rs: list[dict]) -> str:
    """What the models that adapt to the target (AdaBN, DANN, CORAL, self-training) saw of
    the real set, unlabelled, as ``split.target_part`` set it for the board's rows: each
    distinct target once."""
    def part_of(r):  # a board read back from its CSV has NaN where a record had none
        return r["target_part"] if isinstance(r.get("target_part"), str) else "test"

    # an adapter's record says its scope (0db16a2 on); a board of older records says none
    whole = any(r.get("target_scope") == "import" for r in rs)
    said = []
    for part in sorted({part_of(r) for r in rs}):
        if part == "test" and whole:
            said.append("every window of the test import, whatever its condition, the test "
                        "windows among them (transductive)")
        elif part == "test":
            said.append("the windows their task scores (transductive: so records from "
                        "before 0db16a2 hold, the real labels choosing those windows on detect "
                        "and size; a later adapter's record says it saw every window of the "
                        "import)")
        elif part == "first_half":
            said.append(("the first half in time of each recording of the test import, "
                         "whatever its condition" if whole else
                         "the first half in time of each test recording")
                        + ", every model here then scored on the second half")
        else:
            seen = {}
            for r in rs:
                if part_of(r) == part:
                    seen.setdefault(str(r.get("target_content_hash")), r)
            for h, r in seen.items():
                shared = r.get("target_files_shared_with_test")
                try:
                    rows, shared = int(r.get("target_rows")), int(shared)
                except (TypeError, ValueError):
                    rows = shared = None
                if r.get("target_same_as_test") is True:
                    said.append("the test windows themselves, as split.target_dir "
                                f"`{r.get('target_dataset')}` (transductive)")
                    continue
                said.append(
                    f"every window of the import `{r.get('target_dataset')}` (content "
                    f"{h[:12]}, {rows} windows; "
                    + ("its files counted against the test set's: unknown)" if shared is None
                       else "none of its files in the test set)" if shared == 0 else
                       f"{shared} of its files also in the test set: transductive there)"))
    return ("Adapting models (AdaBN, DANN, CORAL, self-training) saw, unlabelled, "
            + "; ".join(said) + ".")


def sim2real_table(rows: list[dict], task: str) -> list[str]:
    """The sim-to-real results of ``task`` with their controls, fitted on the synthetic
    training windows and scored on the same real windows; each model's validation score and
    its real score under the label-free corrections; the rule's pick marked."""
    rs = [r for r in rows if r["task"] == task and r["split"] == "sim2real"]
    chosen, by_history = pick(rs), history_pick(rs)
    shown = shown_corrections(rs)
    f1 = task == "size"  # the size aim is set in macro-F1: the model's and its placebo's
    hauc = by_history is not None  # the history's AUROC, a column where it picks
    lines = [f"## {task} / sim2real: trained on synthetic, tested on `{rs[0]['test_dataset']}`",
             "", "Balanced accuracy on the real windows (normalisation: "
             f"{', '.join(sorted({r['normalize'] for r in rs}))}); the controls score the same "
             "windows: an RMS and a kurtosis threshold fitted on the synthetic training "
             "windows, and the model with its envelope lines read at wrong frequencies "
             "(placebo). A model that does not beat every control by 0.05 at every seed says "
             "so. Recording votes: the balanced accuracy of each recording's majority vote. The "
             "interval: a bootstrap over the test recordings "
             f"({_recordings_phrase(rs)}: as wide as its fewest class makes it). Validation: "
             "the model's balanced accuracy on its synthetic validation windows "
             f"({', '.join(sorted({r.get('validation_scheme', '-') for r in rs}))}: rig_shift "
             "holds out the rigs toward a corner of the randomised rig space), the score a "
             "user without real labels can read; the pick (marked) is the highest. "
             + _adapted_phrase(rs) + "Corrected "
             "(no real label read): val offsets, per-class offsets of the log-probabilities "
             "chosen on the validation windows (with two classes, the threshold); EM prior, "
             "the target's class priors re-estimated from its unlabelled windows (Saerens et "
             "al. 2002). Beats its controls, corrected alike: the corrected model against the "
             "RMS and kurtosis controls and its placebo, each at the better of its score as "
             "it stands and under the same correction (each's own validation windows set its "
             "offsets), by the same margin. "
             + (HISTORY_PHRASE if "history" in shown else "")
             + (HISTORY_AUROC_PHRASE if hauc else "")
             + (F1_PHRASE if f1 else "")
             + (SINGLE_CLASS_PHRASE if single_class_test(rs) else "")
             + target_phrase(rs),
             "",
             "| rank | model | balanced accuracy | 95 % interval | AUROC | RMS control | "
             "kurtosis control | placebo | "
             + ("macro-F1 | placebo macro-F1 | the aim in macro-F1 | " if f1 else "")
             + "beats its controls | recording votes, balanced | validation | "
             + ("history's AUROC | " if hauc else "")
             + " | ".join(f"corrected: {CORRECTION_NAMES[c]}" for c in shown)
             + " | beats its controls, corrected alike ("
             + " / ".join(CORRECTION_NAMES[c] for c in shown) + ") | seeds |",
             "|---|---|---|---|---|---|---|---|---|---|---|"
             + "---|" * (len(shown) + 3 * f1 + hauc) + "---|---|"]
    for r in rs:
        mark = (" (pick)" if r is chosen else "") + (" (history pick)" if r is by_history else "")
        lines.append(
            f"| {r['rank']} | {r['model']}{mark} | "
            f"{format_mean_std(r['real_balanced_accuracy'], r['real_balanced_accuracy_std'])} | "
            f"{_interval(r)} | {format_mean_std(r['real_auroc'], r['real_auroc_std'])} | "
            + " | ".join(format_mean_std(r[f"control_{c}"], None) for c in CONTROLS)
            + (f" | {format_mean_std(r.get('macro_f1', math.nan), r.get('macro_f1_std'))} | "
               f"{format_mean_std(r.get('control_placebo_macro_f1', math.nan), None)} | "
               f"{_verdict(r.get('size_aim_macro_f1'))}"
               if f1 else "")
            + f" | {'yes' if r['beats_controls'] else '**no**'} | "
            f"{format_mean_std(r['vote_balanced_accuracy'], None, 2)} | "
            f"{format_mean_std(r.get('validation_balanced_accuracy', math.nan), None, 2)}"
            f"{' (a)' if _adapted(r) else ''} | "
            + (format_mean_std(r.get("history_auroc", math.nan), None) + " | " if hauc else "")
            + " | ".join(format_mean_std(r.get(f"corrected_{c}", math.nan), None, 2)
                         for c in shown)
            + " | " + " / ".join(_verdict(r.get(f"beats_controls_{c}")) for c in shown)
            + f" | {r['seeds']} |")
    summary = [x for x in (pick_summary(rs), history_pick_summary(rs)) if x]
    return (lines + _one_class_rows(rs, task, len(shown) + hauc)
            + ([""] + summary if summary else [])
            + [""])


#: what the size table's macro-F1 columns are
F1_PHRASE = ("Macro-F1, the size aim's measure: the model's on the real windows, its "
             "placebo's (- on a record from before it was kept, or a model with no placebo), "
             "and the aim (macro-F1 0.5 or more, above the placebo's by the same margin, at "
             "every seed; - where a seed lacks either); the board's other verdicts read "
             "balanced accuracy. ")
#: the size aim's macro-F1 (the sim-to-real board's aim: ball sizing at 0.5, beating its placebo)
F1_AIM = 0.5


#: which validation windows the copy that validates an adapter adapts to and scores, by
#: ``split.target_part`` (``Sim2RealStep.validation_parts``)
ADAPTED_PARTS = {"test": "every validation window, each scored",
                 "first_half": "the first half of each validation simulation, the second "
                               "halves scored",
                 "dir": "every other validation simulation of each class, the others scored"}


def _adapted(r: dict) -> bool:
    """Whether a row's model was validated adapted to the validation windows (a board read
    back from its CSV by ``read_board`` has the flag typed back, or NaN before it)."""
    return r.get("validation_adapted") is True


def _adapted_phrase(rs: list[dict]) -> str:
    """What (a) marks on the board, and how the other adapting models were validated."""
    said = []
    if any(_adapted(r) for r in rs):
        parts = sorted({r["validation_adapted_part"] for r in rs if _adapted(r)
                        and r.get("validation_adapted_part") in ADAPTED_PARTS})
        said.append("(a): a model that adapts, validated as it is used: a copy trained alike "
                    "and adapted, unlabelled, to validation windows as split.target_part "
                    f"chose the real ones ({', '.join(parts) or 'test'}: "
                    + "; ".join(ADAPTED_PARTS[p] for p in parts or ["test"])
                    + ") scores them, and its val offsets are chosen there.")
    if any(r.get("validation_adapted") is False for r in rs):
        said.append("An adapting model without (a) read the validation windows through its "
                    "adaptation to the real target (split.validate_adapted=false).")
    return " ".join(said) + (" " if said else "")


def _verdict(v) -> str:
    """yes / no, or - where a board's records do not say (NaN: before the corrected
    controls)."""
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else (
        "yes" if v else "no")


#: what the history threshold is, in a table's words
HISTORY_PHRASE = ("History threshold: the healthy decision set at the 99th percentile of "
                  "the fault scores of the machine's healthy history windows (held out of "
                  "training and testing; of fewer than 100, every one but the highest called "
                  "healthy), the controls' and the placebo's alike by their own scores on the "
                  "history. ")

#: what the history's AUROC column is
HISTORY_AUROC_PHRASE = ("History's AUROC: the AUROC of the history threshold's score between "
                        "the healthy history and the machine's windows that no label chose "
                        "(every window of the import less the history, whatever its "
                        "condition: the adapters' target), no label read; in expectation "
                        "a * AUROC + (1 - a) / 2 for the share a of faults among them, one a "
                        "for every model, where the healthy ones score as the history does: "
                        "then it ranks the models as their true AUROC does. The history pick "
                        "(marked) is the highest, its decision at the history threshold. ")


def _one_class_rows(rs: list[dict], task: str, n_corrections: int = 2) -> list[str]:
    """The one-class controls of a history-based training set, as control rows under the
    models (one per control: each is fitted on the history alone, the same for every model),
    and a line saying which history windows left the test set; on size and diagnose, that
    they cannot answer. ``n_corrections``: the table's columns between validation and the
    verdicts (the corrections, and the history's AUROC where it is shown)."""
    hist = [r for r in rs if r.get("history_test_windows_dropped") is not None]
    if not hist:
        return []
    if hist[0].get("history_named_by") == "split.history_recordings":
        frac = hist[0].get("history_fraction")
        note = [f"The healthy history (split.history_recordings: recording(s) "
                f"{hist[0].get('history_recordings')}, the first "
                f"{format_mean_std(100 * frac, None, 0) if isinstance(frac, float) else '?'} % "
                f"of each) was held out of training and testing: its "
                f"{hist[0]['history_test_windows_dropped']} windows were dropped from the test "
                "set."]
    else:
        note = [f"The training set stands on the target's healthy history: its "
                f"{hist[0]['history_test_windows_dropped']} history windows were dropped from "
                "the test set."]
    if task != "detect":
        return ["", *note, "The one-class controls (fitted on the history alone) say healthy "
                "or not: they answer the detect task only."]
    rows = []
    for c, what in ONE_CLASS.items():
        ba, _ = _mean_std(r.get(f"control_{c}") for r in hist)
        au, _ = _mean_std(r.get(f"control_{c}_auroc") for r in hist)
        rows.append(f"| control | {what} (one-class) | {format_mean_std(ba, None)} | - | "
                    f"{format_mean_std(au, None)} | - | - | - | - | - | - | "
                    + "- | " * n_corrections + "- | - |")
    return rows + ["", *note]


def _plots(records: list[dict], out_dir: str) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    for task, split in sorted({(r["task"], r["split"]) for r in records
                               if r["task"] in CONFUSION_TASKS}):
        rs = [r for r in records if r["task"] == task and r["split"] == split]
        models = sorted({r["model"] for r in rs})
        fig, axes = plt.subplots(1, len(models), figsize=(3.2 * len(models), 3.4), squeeze=False)
        for ax, model in zip(axes[0], models):
            mats = [np.array(r["metrics"]["confusion"], float) for r in rs if r["model"] == model]
            cm = np.mean(mats, axis=0)
            cm = cm / np.maximum(cm.sum(axis=1, keepdims=True), 1)
            ax.imshow(cm, vmin=0, vmax=1, cmap="Blues")
            names = rs[0]["class_names"]
            ax.set_xticks(range(len(names)), names, rotation=90, fontsize=7)
            ax.set_yticks(range(len(names)), names, fontsize=7)
            ax.set_title(model, fontsize=9)
            for i in range(len(names)):
                for j in range(len(names)):
                    ax.text(j, i, f"{cm[i, j]:.2f}", ha="center", va="center", fontsize=6,
                            color="white" if cm[i, j] > 0.5 else "black")
        fig.suptitle(f"{task} / {split}: confusion matrices (rows: true, normalised)")
        fig.tight_layout()
        path = os.path.join(out_dir, f"confusion_{task}_{split}.png")
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    for task in sorted({r["task"] for r in records}):
        for split in sorted({r["split"] for r in records if r["task"] == task}):
            rs = [r for r in records if r["task"] == task and r["split"] == split]
            if not any(k not in ("inf", "unknown") for r in rs
                       for k in r["metrics"]["accuracy_by_snr"]):
                continue  # no SNR levels (a real test set, or noise-free data): no curve
            fig, ax = plt.subplots(figsize=(6, 4))
            for model in sorted({r["model"] for r in rs}):
                per = defaultdict(list)
                for r in rs:
                    if r["model"] == model:
                        for k, v in r["metrics"]["accuracy_by_snr"].items():
                            if k not in ("inf", "unknown"):  # unknown: a real recording's
                                per[float(k)].append(v)
                snrs = sorted(s for s in per if -4 <= s <= 10)
                if snrs:
                    ax.plot(snrs, [np.mean(per[s]) for s in snrs], marker="o", label=model)
            ax.set_xticks(WDCNN_SNRS)
            ax.set_xlabel("SNR (dB)")
            ax.set_ylabel("test accuracy")
            ax.set_title(f"{task} / {split}: accuracy against SNR")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
            fig.tight_layout()
            path = os.path.join(out_dir, f"accuracy_vs_snr_{task}_{split}.png")
            fig.savefig(path, dpi=110)
            plt.close(fig)
            written.append(path)
    return written


def build(results_dir: str, plots: bool = True) -> tuple[str, list[dict], list[str]]:
    """Aggregate ``results_dir``; write leaderboard.md/.csv, runs.csv (and plots); return the
    markdown."""
    records = load_results(results_dir)
    rows = aggregate(records)
    md = to_markdown(rows, records[0]["dataset"])
    with open(os.path.join(results_dir, "leaderboard.md"), "w") as f:
        f.write(md + "\n")
    fields = ["task", "split", "rank", "model", "seeds"] + sorted(
        {k for r in rows for k in r} - {"task", "split", "rank", "model", "seeds", "seed_list"})
    with open(os.path.join(results_dir, "leaderboard.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    write_runs(records, os.path.join(results_dir, "runs.csv"))
    written = _plots(records, results_dir) if plots else []
    return md, rows, written


RUN_FIELDS = ("task", "split", "model", "seed", "macro_f1", "macro_f1_lo", "macro_f1_hi",
              "accuracy", "auroc", "mae_mm", "n_train", "n_train_of", "n_val", "n_val_of",
              "n_test", "n_test_simulations", "train_seconds", "inference_windows_per_second",
              "epochs", "torch_threads", "split_seed", "test_rows_hash", "content_hash",
              "git_commit", "cpu") + tuple(f"wall_{p}" for p in PHASES)


def run_row(r: dict) -> dict:
    """One result as a flat row: its scores, what it trained on, and where it came from."""
    m = r["metrics"]
    lo, hi = m.get("ci95", {}).get("macro_f1", (None, None))
    torch_ = r.get("torch") or {}
    return {"task": r["task"], "split": r["split"], "model": r["model"], "seed": r["seed"],
            "macro_f1": m.get("macro_f1"), "macro_f1_lo": lo, "macro_f1_hi": hi,
            "accuracy": m.get("accuracy"), "auroc": m.get("auroc"), "mae_mm": m.get("mae_mm"),
            "n_train": r.get("n_train"),
            "n_train_of": (r.get("train_subsample") or {}).get("of"),
            "n_val": r.get("n_val"), "n_val_of": (r.get("val_subsample") or {}).get("of"),
            "n_test": r.get("n_test"), "n_test_simulations": r.get("n_test_simulations"),
            "train_seconds": r.get("train_seconds"),
            "inference_windows_per_second": r.get("inference_windows_per_second"),
            "epochs": r.get("epochs"),  # a torch model's epochs run (empty for others)
            "torch_threads": torch_.get("threads"), "split_seed": r.get("split_seed"),
            "test_rows_hash": r.get("test_rows_hash"),
            "content_hash": r["dataset"].get("content_hash"), "git_commit": r.get("git_commit"),
            "cpu": (r.get("machine") or {}).get("cpu"),
            # the run's wall-clock seconds by stage (records written before them: empty)
            **{f"wall_{p}": (r.get("timing") or {}).get(p) for p in PHASES}}


def write_runs(records: list[dict], path: str) -> None:
    """``runs.csv``: every result file as one row (``run_row``), sorted by task, split, model
    and seed: the board's provenance, small enough to publish beside it."""
    rows = sorted((run_row(r) for r in records),
                  key=lambda x: (x["task"], x["split"], x["model"], x["seed"]))
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=RUN_FIELDS)
        w.writeheader()
        w.writerows(rows)


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def across_draws(boards: list[list[dict]], task: str) -> tuple[list[dict], str]:
    """The sim-to-real rows of one ``task`` on several boards, one per draw of the
    simulations (the same preset generated with other dataset seeds, tested on the same real
    set): per model present on every board, its real balanced accuracy per draw and their
    mean, on how many draws it beats its controls, its rig-shift validation score per draw
    and their mean, and under each label-free correction (``CORRECTIONS``) its corrected score
    per draw (NaN where a board has none) and on how many draws it beats its controls
    corrected alike; and the pick across the draws, the model of the highest mean validation
    (ties by name), which reads no real label. A board of another real set is refused: the
    draws must be scored on the same windows."""
    per = [{r.get("model"): r for r in b
            if r.get("split") == "sim2real" and r.get("task") == task} for b in boards]

    def said(key):  # a board read back from its CSV has NaN where a row had nothing (a
        # board written before the real set's hash was in it: its name and recordings)
        return {r.get(key) for b in per for r in b.values() if isinstance(r.get(key), str)}

    for key in ("test_dataset", "test_recordings", "test_dataset_hash"):
        if len(said(key)) > 1:
            raise UserError(f"the boards were scored on different real sets ({key}: "
                            f"{'; '.join(sorted(said(key)))}); draws compare on one: give "
                            "boards tested on the same split.test_dir")
    models = sorted(set.intersection(*(set(b) for b in per))) if per else []
    for k, b in enumerate(per):  # a board is a file someone may hand over: numbers or refused
        for m in models:
            real = b[m].get("real_balanced_accuracy")
            val = b[m].get("validation_balanced_accuracy")
            if not isinstance(m, str) or not _finite(real) or not (
                    val is None or isinstance(val, float) and math.isnan(val) or _finite(val)):
                raise UserError(f"board {k} (draw {k}): the {task} row of model {m!r} holds "
                                f"real_balanced_accuracy {real!r}, validation_balanced_accuracy "
                                f"{val!r}; a board's scores are numbers: rebuild it with "
                                "brsbench-leaderboard")
    rows = []
    for m in models:
        real = [float(b[m]["real_balanced_accuracy"]) for b in per]
        val = [math.nan if b[m].get("validation_balanced_accuracy") is None
               else float(b[m]["validation_balanced_accuracy"]) for b in per]
        beats = [b[m].get("beats_controls") is True for b in per]
        corrected = {c: [float(b[m][f"corrected_{c}"]) if _finite(b[m].get(f"corrected_{c}"))
                         else math.nan for b in per] for c in CORRECTIONS}
        beats_corr = {c: [b[m].get(f"beats_controls_{c}") is True for b in per]
                      for c in CORRECTIONS}
        # the history's AUROC per draw (NaN where a board names no history, or predates it)
        hauc = [float(b[m]["history_auroc"]) if _finite(b[m].get("history_auroc"))
                else math.nan for b in per]
        rows.append({"model": m, "real": real, "real_mean": float(np.mean(real)),
                     "beats_per": beats, "beats": sum(beats),
                     "validation": val, "validation_mean": float(np.mean(val)),
                     "corrected": corrected, "beats_corrected_per": beats_corr,
                     "beats_corrected": {c: sum(v) for c, v in beats_corr.items()},
                     "history_auroc": hauc, "history_auroc_mean": float(np.mean(hauc)),
                     "single_class": single_class_test([b[m] for b in per])})
    live = [r for r in rows if math.isfinite(r["validation_mean"])]
    if not live:
        return rows, ""
    pick = min(live, key=lambda r: (-r["validation_mean"], r["model"]))
    best = max(rows, key=lambda r: (r["real_mean"], r["model"]))
    gap = best["real_mean"] - pick["real_mean"]
    return rows, (f"The pick across the {len(per)} draws (the highest mean rig-shift validation, "
                  f"{pick['validation_mean']:.2f}; no real label read): **{pick['model']}**, "
                  f"real {' / '.join(f'{v:.2f}' for v in pick['real'])} (mean "
                  f"{pick['real_mean']:.2f}), beating its controls on {pick['beats']} of "
                  f"{len(per)}" + (" on windows of one class (no best real mean is named)."
                                   if pick["single_class"] else
                                   " — the best real mean." if gap <= 0 else
                                   f"; the best real mean is {best['model']}'s, "
                                   f"{best['real_mean']:.2f} ({gap:.2f} above)."))


def history_pick_across_draws(rows: list[dict], task: str) -> str:
    """The history's pick across draws (``across_draws``' rows): the model of the highest
    mean history's AUROC, every draw's finite (ties by name), with its real score under the
    history threshold per draw and on how many draws it beats its controls corrected alike,
    beside the best mean under that threshold; empty off ``HISTORY_PICK_TASKS`` or where no
    draw has the figure, and a sentence saying why where some draws have it and not all, or
    the pick has no score under the threshold on a draw. It reads no label."""
    live = [r for r in rows if math.isfinite(r.get("history_auroc_mean", math.nan))]
    if task not in HISTORY_PICK_TASKS:
        return ""
    if not live:
        some = [r["model"] for r in rows
                if any(math.isfinite(v) for v in r.get("history_auroc", []))]
        return ("" if not some else
                "The history's pick across the draws cannot be named: no model has the "
                "history's AUROC on every draw (a board without a named history, or built "
                "from records before it); give boards that all name one.")
    n = len(live[0]["history_auroc"])
    pick = min(live, key=lambda r: (-r["history_auroc_mean"], r["model"]))
    under = {r["model"]: r["corrected"]["history"] for r in rows
             if all(math.isfinite(v) for v in r["corrected"]["history"])}
    if pick["model"] not in under:
        return (f"The history's pick across the {n} draws would be **{pick['model']}** (the "
                f"highest mean history's AUROC, {pick['history_auroc_mean']:.3f}), but a draw "
                "holds no score of it under the history threshold: rebuild that board from "
                "records that have one.")
    mean = {m: float(np.mean(v)) for m, v in under.items()}
    best = max(mean, key=lambda m: (mean[m], m == pick["model"]))
    gap = mean[best] - mean[pick["model"]]
    return (f"The history's pick across the {n} draws (the highest mean history's AUROC, "
            f"{pick['history_auroc_mean']:.3f}; no label read): "
            f"**{pick['model']}**, real under the history threshold "
            f"{' / '.join(f'{v:.2f}' for v in under[pick['model']])} (mean "
            f"{mean[pick['model']]:.2f}), beating its controls corrected alike on "
            f"{pick['beats_corrected']['history']} of {n}"
            + (" on windows of one class (no best mean under it is named)."
               if pick.get("single_class") else
               " — the best mean under it." if gap <= 0 else
               f"; the best mean under it is {best}'s, {mean[best]:.2f} ({gap:.2f} above)."))
