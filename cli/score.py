"""``brsbench-score keys`` (a split's fixed test windows) and ``brsbench-score score`` (a
predictions file for them, into the results JSON of ``brsbench-bench``)."""

from __future__ import annotations

import argparse
import os

import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from brsbench.errors import UserError
from brsbench.files import atomic_path, write_json_atomic
from brsbench.models.score import score_predictions, test_keys
from brsbench.models.tasks import TASKS

from . import guarded


def run(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="brsbench-score",
                                 description="Export a split's fixed test windows; score "
                                             "predictions made for them elsewhere.")
    sub = ap.add_subparsers(dest="cmd", required=True)
    for name, text in (("keys", "the test windows' keys, with the dataset's content hash"),
                       ("score", "a predictions file into a results JSON (and the board)")):
        s = sub.add_parser(name, help=text)
        if name == "score":
            s.add_argument("predictions", help="a .csv or .parquet of sim_id, window_index, "
                                               "snr_db, content_hash, p_<class>...")
        s.add_argument("data_dir", help="the dataset")
        s.add_argument("--task", default="detect", choices=TASKS)
        s.add_argument("--split", default="iid")
        s.add_argument("--split-seed", type=int, default=0)
        if name == "keys":
            s.add_argument("--out", required=True, help="a .csv or .parquet file")
        else:
            s.add_argument("--model", required=True, help="the name the result goes under")
            s.add_argument("--results-dir", default="results")
            s.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    if a.cmd == "keys":
        if not a.out.endswith((".csv", ".parquet")) or os.path.isdir(a.out):
            raise UserError(f"--out must be a .csv or .parquet file, got {a.out!r}; e.g. --out "
                            "keys.csv")
        cols, info = test_keys(a.data_dir, a.task, a.split, a.split_seed)
        table = pa.table(cols)
        os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
        with atomic_path(a.out) as tmp:  # an interrupted export leaves no partial file
            if a.out.endswith(".csv"):
                pacsv.write_csv(table, tmp)
            else:
                pq.write_table(table, tmp)
        write_json_atomic(a.out + ".json", info)
        print(f"{info['windows']} test windows of {a.task}/{a.split} (split_seed "
              f"{a.split_seed}) of {info['dataset']} (content {info['content_hash']}) -> {a.out}"
              f"; predictions need the columns {info['columns']}")
        return
    rec = score_predictions(a.predictions, a.data_dir, task=a.task, split=a.split,
                            model=a.model, results_dir=a.results_dir, seed=a.seed,
                            split_seed=a.split_seed)
    m = rec["metrics"]
    print(f"{a.model} {a.task}/{a.split}: macro-F1 {m['macro_f1']:.3f} "
          f"[{m['ci95']['macro_f1'][0]:.3f}, {m['ci95']['macro_f1'][1]:.3f}], accuracy "
          f"{m['accuracy']:.3f} on {rec['n_test']} windows; wrote "
          f"{a.results_dir}/{a.task}/{a.split}/{a.model}/seed{a.seed}.json")


def main(argv: list[str] | None = None) -> None:
    """``brsbench-score keys DATA_DIR --out keys.csv`` and ``brsbench-score score PRED.csv
    DATA_DIR --model NAME`` (exit 2 on bad input)."""
    guarded(run, argv)
