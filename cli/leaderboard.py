"""``brsbench-leaderboard RESULTS_DIR``: print the leaderboard and write its files."""

from __future__ import annotations

import argparse

from brsbench.models.leaderboard import build

from . import guarded


def run(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="brsbench-leaderboard",
                                 description="Aggregate brsbench-bench results over seeds.")
    ap.add_argument("results_dir")
    ap.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    args = ap.parse_args(argv)
    md, _, written = build(args.results_dir, plots=not args.no_plots)
    print(md)
    print(f"wrote {args.results_dir}/leaderboard.md, leaderboard.csv"
          + (f" and {len(written)} plots" if written else ""))


def main(argv: list[str] | None = None) -> None:
    """``brsbench-leaderboard RESULTS_DIR``: print the leaderboard and write its files."""
    guarded(run, argv)
