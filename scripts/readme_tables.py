"""The README's result tables, generated from the committed result files, never typed.

    python scripts/readme_tables.py           # rewrite the tables in README.md
    python scripts/readme_tables.py --check   # exit 1 if README.md differs (a test runs it)

Each table sits between ``<!-- table:NAME -->`` and ``<!-- /table:NAME -->`` in README.md and
is rendered from a ``leaderboard.csv`` under ``docs/results/`` (``brsbench-leaderboard``
writes it beside the results it aggregates).
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path

from brsbench.models.leaderboard import format_mean_std, read_board, summary_matrix

ROOT = Path(__file__).resolve().parents[1]


def _rows(name: str) -> list[dict]:
    return read_board(str(ROOT / "docs" / "results" / name / "leaderboard.csv"))


def board(name: str, intervals: bool = False) -> str:
    """The board's summary matrix (``brsbench.models.leaderboard.summary_matrix``): macro-F1
    per model and task/split (with each entry's 95 % interval, if asked); bold, the best of
    each column and every entry a paired bootstrap cannot tell from it."""
    return "\n".join(summary_matrix([r for r in _rows(name) if r["split"] != "sim2real"],
                                    intervals=intervals))


def sim2real(name: str) -> str:
    """The sim-to-real board: real balanced accuracy per task with its placebo, the controls,
    and whether the model beats them."""
    def pm(mean, std) -> str:
        return format_mean_std(mean, std, 2)

    rows = [r for r in _rows(name) if r["split"] == "sim2real"]
    by = {(r["model"], r["task"]): r for r in rows}
    models = sorted({r["model"] for r in rows},
                    key=lambda m: -by.get((m, "detect"), {}).get("real_balanced_accuracy", math.nan))
    out = ["| model | detect | AUROC | placebo | size (5 classes) | placebo | "
           "beats its controls (detect / size) |", "|---|---|---|---|---|---|---|"]
    for m in models:
        d, s = by.get((m, "detect"), {}), by.get((m, "size"), {})
        beats = " / ".join("-" if not x else ("yes" if x.get("beats_controls") is True
                                               else "no") for x in (d, s))
        out.append(f"| {m} | {pm(d.get('real_balanced_accuracy'), d.get('real_balanced_accuracy_std'))}"
                   f" | {pm(d.get('real_auroc'), None)} | {pm(d.get('control_placebo'), None)}"
                   f" | {pm(s.get('real_balanced_accuracy'), s.get('real_balanced_accuracy_std'))}"
                   f" | {pm(s.get('control_placebo'), None)} | "
                   + beats + " |")
    any_d = next(r for r in rows if r["task"] == "detect")
    any_s = next(r for r in rows if r["task"] == "size")
    for c in ("rms", "kurtosis"):
        out.append(f"| {c.upper() if c == 'rms' else c} control | "
                   f"{pm(any_d[f'control_{c}'], None)} | | | {pm(any_s[f'control_{c}'], None)}"
                   " | | |")
    return "\n".join(out)


TABLES = {"small": lambda: board("small"),
          "benchmark": lambda: board("benchmark", intervals=True),
          "sim2real_cwru": lambda: sim2real("sim2real_cwru")}


def render(text: str) -> str:
    for name, make in TABLES.items():
        pattern = re.compile(rf"(<!-- table:{name} -->\n)(?:.*?\n)?(<!-- /table:{name} -->)",
                             re.S)
        if not pattern.search(text):
            raise SystemExit(f"README.md has no <!-- table:{name} --> block")
        text = pattern.sub(lambda m: m.group(1) + make() + "\n" + m.group(2), text)
    return text


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args()
    path = ROOT / "README.md"
    old = path.read_text()
    new = render(old)
    if a.check:
        if new != old:
            print("README.md's result tables differ from docs/results/; run "
                  "python scripts/readme_tables.py", file=sys.stderr)
            return 1
        return 0
    path.write_text(new)
    print("README.md tables rewritten from docs/results/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
