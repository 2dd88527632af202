"""``brsbench-paper --out DIR``: the paper's figure 4 and table 2 from this simulator."""

from __future__ import annotations

import argparse

from brsbench.analysis.paper import write_paper

from . import guarded


def run(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="brsbench-paper",
                                 description="The source paper's figure 4 (responses for "
                                             "0.15/0.3/0.6 mm at 4000 rpm) and table 2 "
                                             "(frequencies at 6000 rpm), side by side with "
                                             "the paper's numbers.")
    ap.add_argument("--out", default="results/paper", help="output folder (results/paper)")
    ap.add_argument("--duration", type=float, default=1.0,
                    help="record length of figure 4, s (1.0)")
    ap.add_argument("--table-duration", type=float, default=4.0,
                    help="record length of table 2, s (4.0: 0.25 Hz bins)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    res = write_paper(args.out, duration_s=args.duration, table_duration_s=args.table_duration,
                      seed=args.seed)
    print("Figure 4 (4000 rpm, acc_y4):\n" + res["figure4_md"])
    print("\nTable 2 (6000 rpm):\n" + res["table2_md"])
    print("\nwrote " + ", ".join(res["paths"].values()))


def main(argv: list[str] | None = None) -> None:
    """``brsbench-paper --out DIR``: the paper's figure 4 and table 2 from this simulator."""
    guarded(run, argv)
