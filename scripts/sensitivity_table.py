"""The sensitivity table of the sim-to-real board to its preset's randomisation ranges.

    python scripts/sensitivity_table.py --preset cwru --results results/sensitivity \
        --widths 0.5 1.5 --base results/sim2real_cwru [--out docs/results/sensitivity]

For each model and task: the real balanced accuracy (and the rig-shift validation score, the
one a user can read) at each width, seed 0, the base board's seed 0 at width 1. Reads the
results through ``ResultRecord.read`` (a damaged record is refused by name), and writes
``README.md`` under ``--out``.
"""

from __future__ import annotations

import argparse
import glob
import os
import sys

from brsbench.models.record import ResultRecord

TASKS = ("detect", "size", "diagnose")


def _scores(results_dir: str) -> dict:
    """``(model, task) -> (validation, real)`` of the seed-0 sim2real records under it."""
    out = {}
    for path in sorted(glob.glob(os.path.join(results_dir, "*", "sim2real", "*", "seed0.json"))):
        rec = ResultRecord.read(path).to_dict()
        s2r = rec.get("sim2real") or {}
        out[(rec["model"], rec["task"])] = (
            (s2r.get("validation") or {}).get("balanced_accuracy"),
            s2r["model"]["balanced_accuracy"])
    return out


def table(base: str, results: str, preset: str, widths: list[str]) -> str:
    cols = sorted([("1", base)] + [(w, os.path.join(results, f"{preset}_w{w.replace('.', 'p')}"))
                                   for w in widths], key=lambda c: float(c[0]))
    got = {w: _scores(d) for w, d in cols}
    missing = [d for (w, d) in cols if not got[w]]
    if missing:
        raise SystemExit(f"no seed-0 sim2real results under {missing}; run "
                         "scripts/run_sensitivity.sh first")
    models = sorted({m for (m, _) in got["1"]} & {m for w in widths for (m, _) in got[w]})
    fmt = lambda v: "-" if v is None else f"{v:.2f}"  # noqa: E731
    lines = [f"# Sensitivity of the sim-to-real board to the `{preset}` preset's ranges", "",
             "Real balanced accuracy (rig-shift validation in brackets: what a user without "
             "real labels reads), seed 0, `normalize=recording`, at each `randomize_width` "
             "(every randomise range scaled about its centre; log scale for positive ranges). "
             "The widths are fixed in scripts/run_sensitivity.sh, chosen by nothing real.", "",
             "| model | task | " + " | ".join(f"width {w}" for w, _ in cols) + " |",
             "|---|---|" + "---|" * len(cols)]
    for m in models:
        for t in TASKS:
            cells = [got[w].get((m, t)) for w, _ in cols]
            if not any(cells):
                continue
            lines.append(f"| {m} | {t} | " + " | ".join(
                "-" if c is None else f"{fmt(c[1])} ({fmt(c[0])})" for c in cells) + " |")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--preset", default="cwru")
    ap.add_argument("--results", default="results/sensitivity")
    ap.add_argument("--widths", nargs="+", default=["0.5", "1.5"])
    ap.add_argument("--base", default="results/sim2real_cwru")
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    text = table(a.base, a.results, a.preset, a.widths)
    print(text)
    if a.out:
        os.makedirs(a.out, exist_ok=True)
        with open(os.path.join(a.out, "README.md"), "w") as fh:
            fh.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
