"""Where a board's time goes, from its ``runs.csv`` (``brsbench-leaderboard`` writes it).

    python scripts/board_time.py docs/results/benchmark/runs.csv

Per model, per task and per split: the training seconds each record states (for the feature
models their feature extraction included, where the run computed the features rather than
reading them from the feature cache) and the inference seconds (test windows over the
inference rate), summed over the runs, with each one's share. The records time each run in
its own process, so on a board run two at a time the sum is about twice the wall time.
"""

from __future__ import annotations

import argparse
import sys

import pandas as pd


def breakdown(runs: pd.DataFrame, by: str) -> pd.DataFrame:
    """``train_s``, ``infer_s``, ``total_s`` (seconds) and ``share`` per value of ``by``,
    largest first."""
    r = runs.assign(infer_s=runs.n_test / runs.inference_windows_per_second,
                    train_s=runs.train_seconds)
    r["total_s"] = r.train_s + r.infer_s
    out = r.groupby(by)[["train_s", "infer_s", "total_s"]].sum()
    out["runs"] = r.groupby(by).size()
    out["share"] = out.total_s / out.total_s.sum()
    return out.sort_values("total_s", ascending=False)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs_csv")
    a = ap.parse_args(argv)
    try:
        runs = pd.read_csv(a.runs_csv)
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as err:
        print(f"{a.runs_csv}: cannot be read as a runs.csv ({type(err).__name__}); give the "
              "runs.csv brsbench-leaderboard writes", file=sys.stderr)
        return 2
    for col in ("model", "task", "split", "train_seconds", "n_test",
                "inference_windows_per_second"):
        if col not in runs:
            print(f"{a.runs_csv}: no column {col!r}; give the runs.csv brsbench-leaderboard "
                  "writes", file=sys.stderr)
            return 2
    total = breakdown(runs, "model").total_s.sum()
    print(f"{len(runs)} runs, {total / 60:.1f} min of training and inference in all")
    for by in ("model", "task", "split"):
        t = breakdown(runs, by)
        print(f"\n| {by} | runs | train, min | inference, min | share |\n|---|---|---|---|---|")
        for name, row in t.iterrows():
            print(f"| {name} | {row.runs:.0f} | {row.train_s / 60:.1f} | {row.infer_s / 60:.1f} "
                  f"| {100 * row.share:.0f} % |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
