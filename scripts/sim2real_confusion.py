"""The diagnose task's confusion on a sim-to-real board, and a ball detector's alarms on race
faults.

    python scripts/sim2real_confusion.py results/sim2real_cwru \
        [--detect-predictions predictions/knn/predictions.parquet] [--out FILE]

From the board's records (``<results>/diagnose/sim2real/<model>/seed*.json``): each model's
confusion matrix on the real windows, summed over its seeds and given per true class as the
share of its windows (rows: true healthy, ball, inner, outer). From ``brsbench-predict``'s
predictions of a *detect* model on the whole real import (race faults included, which the
detect task itself leaves out): the share of each condition's windows it calls defective, the
alarm rate a ball detector raises on race faults.
"""

from __future__ import annotations

import argparse
import glob
import os
import sys

import numpy as np

from brsbench.errors import USER_ERRORS, UserError
from brsbench.models.record import ResultRecord


def confusions(results: str) -> dict[str, tuple[list[str], np.ndarray, int]]:
    """``model -> (class names, confusion summed over seeds, seeds)`` of the diagnose runs,
    each record read through the board's checked reader (``ResultRecord.read``) and its
    confusion matrix checked: square over the record's classes, counts that are finite and
    not negative, the same classes at every seed."""
    out = {}
    for path in sorted(glob.glob(os.path.join(results, "diagnose", "sim2real", "*",
                                              "seed*.json"))):
        rec = ResultRecord.read(path)
        k = len(rec.class_names)
        try:
            conf = np.asarray(rec.metrics.get("confusion"), dtype=float)
        except (TypeError, ValueError):
            conf = np.empty(0)
        if conf.shape != (k, k) or not np.isfinite(conf).all() or (conf < 0).any():
            raise UserError(f"{path}: metrics.confusion must be a {k} x {k} matrix of counts "
                            f"over {rec.class_names}; rerun the bench for this record")
        names, total, n = out.get(rec.model, (list(rec.class_names), 0.0, 0))
        if list(rec.class_names) != names:
            raise UserError(f"{path}: classes {rec.class_names} differ from the model's other "
                            f"seeds ({names}); rerun the bench for this model")
        out[rec.model] = (names, total + conf, n + 1)
    return out


def table(names: list[str], conf: np.ndarray) -> list[str]:
    share = conf / np.maximum(conf.sum(axis=1, keepdims=True), 1)
    lines = ["| true \\ predicted | " + " | ".join(names) + " | windows |",
             "|---|" + "---|" * (len(names) + 1)]
    for name, row, n in zip(names, share, conf.sum(axis=1)):
        lines.append(f"| {name} | " + " | ".join(f"{v:.2f}" for v in row) + f" | {n:.0f} |")
    return lines


def alarms(path: str) -> list[str]:
    import pyarrow.parquet as pq

    t = pq.read_table(path, columns=["condition", "recording", "predicted"]).to_pandas()
    lines = ["| condition | recordings | windows | called defective |", "|---|---|---|---|"]
    for cond, rows in t.groupby("condition", sort=False):
        lines.append(f"| {cond} | {rows.recording.nunique()} | {len(rows)} | "
                     f"{(rows.predicted == 'defective').mean():.2f} |")
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results")
    ap.add_argument("--detect-predictions")
    ap.add_argument("--out")
    a = ap.parse_args(argv)
    try:
        found = confusions(a.results)
    except USER_ERRORS as err:
        print(err, file=sys.stderr)
        return 2
    if not found:
        print(f"no diagnose sim2real records under {a.results}", file=sys.stderr)
        return 2
    text = [f"# Diagnose on the real windows: confusion per model ({a.results})", "",
            "Rows: the true class; each row gives the share of its windows predicted as each "
            "class, summed over the seeds.", ""]
    for model, (names, conf, n) in sorted(found.items()):
        text += [f"## {model} ({n} seeds)", "", *table(names, conf), ""]
    if a.detect_predictions:
        try:
            counts = alarms(a.detect_predictions)
        except (OSError, KeyError, ValueError) as err:
            print(f"{a.detect_predictions}: cannot be read as brsbench-predict's predictions "
                  f"of a detect model ({type(err).__name__}: {err})", file=sys.stderr)
            return 2
        text += ["## A ball detector on race faults", "",
                 f"`{a.detect_predictions}`: the share of each condition's windows a detect "
                 "model calls defective (the detect task leaves race faults out of its score; "
                 "a detector that alarms on them is the behaviour a user wants on a machine, "
                 "though it cannot say where the fault is).", "", *counts, ""]
    out = "\n".join(text)
    print(out)
    if a.out:
        with open(a.out, "w") as fh:
            fh.write(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
