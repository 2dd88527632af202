"""``brsbench-stats summarize DATASET`` and ``brsbench-stats compare BASELINE DATASET``."""

from __future__ import annotations

import argparse
import json
import sys

from brsbench.datasets.stats import (compare, drift_table, generators_line, load_summary,
                                     summarize, write_summary)

from . import guarded


def _summary(path: str) -> dict:
    return load_summary(path) if path.endswith(".json") else summarize(path)


def run(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="brsbench-stats",
                                 description="Signal statistics of a dataset per condition, "
                                             "and a regression check against a baseline.")
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("summarize", help="statistics per condition group, as JSON")
    s.add_argument("dataset", help="a dataset directory (local path or URI)")
    s.add_argument("--out", help="write the JSON here (default: print it)")
    c = sub.add_parser("compare", help="what drifted beyond the tolerances; exit 1 if any")
    c.add_argument("baseline", help="a summary JSON file, or a dataset directory")
    c.add_argument("dataset", help="a dataset directory, or a summary JSON file")
    args = ap.parse_args(argv)
    if args.cmd == "summarize":
        summary = summarize(args.dataset)
        if args.out:
            write_summary(summary, args.out)
            print(f"{args.dataset}: {len(summary['groups'])} groups, "
                  f"{summary['dataset']['rows']} windows; wrote {args.out}")
        else:
            print(json.dumps(summary, indent=1))
        return
    baseline, current = _summary(args.baseline), _summary(args.dataset)
    drift = compare(baseline, current)
    print(generators_line(baseline, current))
    print(drift_table(drift))
    if drift:
        print(f"\n{len(drift)} statistics drifted from {args.baseline}", file=sys.stderr)
        raise SystemExit(1)


def main(argv: list[str] | None = None) -> None:
    """``brsbench-stats summarize DATASET`` and ``brsbench-stats compare BASELINE DATASET``
    (exit 1 when anything drifted, 2 on bad input)."""
    guarded(run, argv)
