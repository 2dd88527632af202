"""Whether a dataset's ball widths order its windows as the physics does, and how well one
statistic could size them at best (docs/model.md section 25; README "What the size aim asks
of CWRU's balls").

    python scripts/width_order.py DATA_DIR [--synthetic DIR] [--channel 0] [--out FILE]

For the size task's windows of DATA_DIR (healthy and ball; a real import or a synthetic set)
each statistic the feature models read (``brsbench.models.classical.features``: the time
statistics, the 16 band energies, the envelope lines at fs, fc, fb and BPFO) on the windows
as the board scales them (``normalize=recording``), and the RMS unscaled (the level, which
that scaling takes away): each size class's median, the statistic's rank correlation with
the width over the ball windows, ``brsbench.analysis.widths.ordered_bound``, the best
macro-F1 at which the statistic, cut in the classes' order at the places the labels
themselves choose best, sizes the windows, and ``any_order_bound``, the same with the
classes in whichever order scores best. ``--synthetic``: the same on a training set,
what the simulations teach. The labels are read to bound and describe; nothing is fitted.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np
import sklearn

from brsbench.analysis.widths import width_orders
from brsbench.errors import USER_ERRORS, UserError
from brsbench.files import write_text_atomic
from brsbench.models.classical import LINE_COLUMNS, features
from brsbench.models.data import load, recording_groups
from brsbench.models.sim2real import normalize_by_recording
from brsbench.models.tasks import targets

#: the statistics a sizer that follows the physics reads first: the level and impulsiveness
#: a deeper pit raises, and the ball's line
PHYSICAL = ("rms, unscaled", "kurtosis", "crest", "envelope line at fb")


def statistics(data_dir: str, channel: int = 0) -> tuple[dict, np.ndarray, np.ndarray, list]:
    """``(statistics, classes, widths_mm, class_names)`` of the size task's windows of a
    dataset: the statistics named for a reader (see the module's text)."""
    x, labels, meta, _ = load(data_dir)
    if not 0 <= channel < x.shape[1]:
        raise UserError(f"--channel {channel}: {data_dir} holds {x.shape[1]} channel(s)")
    y, names, _ = targets("size", labels, meta)
    rows = np.flatnonzero(y >= 0)
    missing = [n for k, n in enumerate(names) if not (y[rows] == k).any()]
    if missing:
        raise UserError(f"{data_dir} holds no window of the size classes {missing} (its "
                        f"classes are {names}): a width order is read across every class, "
                        "healthy among them; import or generate recordings of each")
    scaled = normalize_by_recording(x, recording_groups(labels))[rows][:, [channel]]
    raw = np.asarray(x[rows][:, channel], dtype=np.float64)
    rate = float(np.asarray(labels["sample_rate_hz"])[rows][0])
    freqs = np.stack([np.asarray(labels[c], dtype=np.float64)[rows] for c in LINE_COLUMNS], 1)
    union = features(rate)
    with sklearn.config_context(enable_metadata_routing=True):
        values = union.fit(scaled, freqs=freqs).transform(scaled, freqs=freqs)
    out = {"rms, unscaled": np.sqrt(np.mean(raw ** 2, axis=1))}
    band = rate / 2 / 16
    for j, name in enumerate(union.get_feature_names_out()):
        short = str(name).split("_", 3)[-1]  # time__ch0_rms -> rms
        if short.startswith("band"):
            b = int(short[4:])
            short = f"band {b} ({b * band:.0f}-{(b + 1) * band:.0f} Hz), share"
        elif short.startswith("env_"):
            short = f"envelope line at {short[4:]}"
        out[short] = values[:, j]
    widths = np.asarray(labels["defect_mm"], dtype=np.float64)[rows]
    return out, y[rows], widths, names


def _order(r: dict, names: list) -> str:
    return " < ".join(names[k] for k in r["any_order"]["order"])


def table(rows: list[dict], names: list) -> str:
    head = ("| statistic | " + " | ".join(f"median, {n}" for n in names)
            + " | Spearman with the width (ball windows) | best macro-F1 in the classes' order "
            "| rising or falling | best macro-F1 in any order | that order, from the lowest |")
    lines = [head, "|" + "---|" * (len(names) + 6)]
    for r in sorted(rows, key=lambda r: -r["bound"]["macro_f1"]):
        rho = "-" if math.isnan(r["spearman"]) else f"{r['spearman']:.2f}"
        lines.append(f"| {r['statistic']} | "
                     + " | ".join(f"{r['medians'][n]:.3g}" for n in names)
                     + f" | {rho} | {r['bound']['macro_f1']:.3f} | {r['bound']['direction']} | "
                     f"{r['any_order']['macro_f1']:.3f} | {_order(r, names)} |")
    return "\n".join(lines)


def summary(rows: list[dict], names: list) -> str:
    top = max(rows, key=lambda r: r["bound"]["macro_f1"])
    anyo = max(rows, key=lambda r: r["any_order"]["macro_f1"])
    phys = [r for r in rows if r["statistic"] in PHYSICAL]
    return (f"Best in the classes' order: {top['statistic']}, {top['bound']['macro_f1']:.3f} "
            f"({top['bound']['direction']}); in any order: {anyo['statistic']}, "
            f"{anyo['any_order']['macro_f1']:.3f} ({_order(anyo, names)}). The physical "
            "readings, in the classes' order and in any: "
            + "; ".join(f"{r['statistic']} {r['bound']['macro_f1']:.3f} and "
                        f"{r['any_order']['macro_f1']:.3f} (Spearman {r['spearman']:.2f})"
                        for r in phys) + ".")


def report(data_dir: str, channel: int) -> str:
    stats, y, widths, names = statistics(data_dir, channel)
    rows = width_orders(stats, y, widths, names, any_order=True)
    counts = ", ".join(f"{n} {int((y == k).sum())}" for k, n in enumerate(names))
    return (f"## `{data_dir}`: {y.size} windows ({counts})\n\n{table(rows, names)}\n\n"
            f"{summary(rows, names)}")


def build(args, argv) -> str:
    """The whole report, the real set's then ``--synthetic``'s."""
    command = " ".join(argv if argv is not None else sys.argv[1:])
    parts = [f"# How the widths order the windows (`python scripts/width_order.py {command}`)",
             "Each statistic's median per size class, its rank correlation with the width over "
             "the ball windows, the best macro-F1 it sizes the windows at when cut in the "
             "classes' order (healthy, then the widths), rising or falling, where the labels "
             "place the cuts best (docs/model.md section 25): a bound for any sizer whose call "
             "steps through the classes in that order, or its reverse, as the statistic grows, "
             "window by window; and the best with its intervals given to the classes in "
             "whichever order scores best, the order the labels choose: what the statistic "
             "parts, in the physics' order or not. The statistics are read on the windows as "
             "the board scales them (each by its recording's RMS), the unscaled RMS beside "
             "them.",
             report(args.data_dir, args.channel)]
    if args.synthetic:
        parts.append(report(args.synthetic, args.channel))
    return "\n\n".join(parts) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("data_dir", help="a dataset with size classes: a real import or synthetic")
    ap.add_argument("--synthetic", help="a synthetic dataset: read alike")
    ap.add_argument("--channel", type=int, default=0)
    ap.add_argument("--out", help="also write the report (markdown) here, whole or not at all")
    args = ap.parse_args(argv)
    try:
        text = build(args, argv)
        if args.out:
            write_text_atomic(args.out, text)  # its folder made, the file whole or absent
    except (*USER_ERRORS, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(text, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
