"""Which fault's lines each recording's envelope carries, and what that allows a diagnosis
(docs/model.md section 23; README "What the recordings carry").

    python scripts/signatures.py DATA_DIR [--band LO HI] [--threshold-db 6] [--harmonics 3]
                                 [--board DIR] [--synthetic DIR] [--lines N,N] [--out FILE]

For every recording of DATA_DIR (a real import, or any dataset: a simulation is a recording)
the envelope spectra of its windows in the feature models' band are averaged and each fault's
family read (``brsbench.analysis.signatures``): BPFO, BPFI, and BSF or 2 BSF, at their first
three harmonics, each line looked for within 1 % of its frequency and read as a height in dB
over the spectrum's median around it; the family that stands out (the highest, at 6 dB or
more) is the one it carries. Printed: each recording's heights, family and margin over the
next family; how many recordings of each class carry each family; the envelope bound (the
balanced accuracy over the windows of a reader that calls each recording by the family it
carries and is right wherever it carries none) and the line reader's (which calls those
healthy). The same is read again on the lines no other family shares (a strong family lifts
another's reading where their harmonics lie within a few hertz; on the 6205, 3 BPFO and 2
BPFI), each family on its first unshared harmonics. ``--lines`` tabulates every line of the
recordings named, with the lines two families share. ``--board`` (a board's diagnose folder, ``<results>/diagnose/sim2real``, scored on
DATA_DIR): each model's window recall split by what its recordings carry (their own class's
family, another's, none), its rig-shift validation score, and how often it agrees with the
envelope (the share of the windows, in the recordings that carry a family, it calls by it: no
label read), with each label-free reading's rank correlation with the real score across the
models. ``--synthetic`` (a synthetic dataset): the same counts over its
simulations, what the training set teaches. Nothing is fitted; the classes are read only to
count and score.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
from collections import Counter

import numpy as np

from brsbench.analysis.signatures import (FAMILIES, HARMONICS, MIN_WINDOWS, NONE,
                                          STANDS_OUT_DB, envelope_bound, label_frequencies,
                                          recording_signatures, window_note)
from brsbench.analysis.spectra import ENVELOPE_BAND_HZ
from brsbench.errors import USER_ERRORS, UserError
from brsbench.files import write_text_atomic
from brsbench.models.data import load, recording_groups, rows_hash, window_keys
from brsbench.models.tasks import DIAGNOSE_CLASSES, balanced_accuracy, diagnose_classes

UNKNOWN = "unknown"


def read_windows(data_dir: str, channel: int = 0) -> tuple[np.ndarray, dict, dict]:
    """A dataset's windows on ``channel`` (``(n, samples)``), its labels and its manifest
    (``models.data.load``, which checks what it reads)."""
    x, labels, _, manifest = load(data_dir)
    if not 0 <= channel < x.shape[1]:
        raise UserError(f"--channel {channel}: {data_dir} holds {x.shape[1]} channel(s)")
    if not len(x):
        raise UserError(f"{data_dir} holds no window")
    return x[:, channel, :], labels, manifest


def signatures(x: np.ndarray, labels: dict, data_dir: str, band_hz, harmonics: int,
               threshold_db: float) -> tuple[list[dict], list[dict]]:
    """The rows of ``recording_signatures`` for a dataset's windows ``x`` and labels (each
    row's ``group`` its recording: the real file's number, or the simulation and its SNR),
    read on every harmonic and, on the same spectra, on the lines no other family shares
    (``with_unshared``)."""
    rates, freqs = label_frequencies(labels, data_dir)
    cls = diagnose_classes(labels)
    names = [DIAGNOSE_CLASSES[c] if c >= 0 else UNKNOWN for c in cls.tolist()]
    key = "recording" if "recording" in labels else "sim_id"
    groups = [int(g) for g in np.asarray(labels[key]).tolist()]
    if key == "sim_id":  # a simulation at each SNR is a recording of its own
        groups = [tuple(r) for r in recording_groups(labels).tolist()]
    rows = recording_signatures(x, groups, names, rates, freqs, band_hz, harmonics,
                                threshold_db, with_unshared=True)
    for r in rows:
        if "unshared_error" in r:
            raise UserError(f"recording {r['group']!r}, on unshared lines: "
                            f"{r['unshared_error']}")
    return rows, [{**r, **r["unshared"]} for r in rows]


def counts_table(rows: list[dict]) -> str:
    """Recordings of each class (rows) by the family they carry (columns)."""
    fams = [n for n, _ in FAMILIES] + [NONE]
    c = Counter((r["class"], r["carries"]) for r in rows)
    classes = [k for k in DIAGNOSE_CLASSES + [UNKNOWN] if any(r["class"] == k for r in rows)]
    out = ["| class \\ carries | " + " | ".join(fams) + " | recordings |",
           "|---" * (len(fams) + 2) + "|"]
    for k in classes:
        n = sum(c[(k, f)] for f in fams)
        out.append(f"| {k} | " + " | ".join(str(c[(k, f)]) for f in fams) + f" | {n} |")
    return "\n".join(out)


def short_line(rows: list[dict]) -> str:
    """What the counts say of the recordings too short to read (``MIN_WINDOWS``)."""
    n = sum(bool(r.get("short")) for r in rows)
    return (f"\n\n{n} recording(s) of fewer than {MIN_WINDOWS} windows, too short to say, "
            "are counted as carrying none." if n else "")


def recordings_table(rows: list[dict], alone: list[dict], labels: dict) -> str:
    """Each recording (a simulation: its id and SNR): its class, load and width where the
    dataset has them, each family's height, the family it carries and by how far it stands
    above the next; and, read on the lines no other family shares (``alone``, the same
    recordings in the same order), the family it carries and the heights."""
    fams = [n for n, _ in FAMILIES]
    extra = [k for k in ("load_hp", "defect_mm") if k in labels]
    key = "recording" if "recording" in labels else "sim_id"
    first = {}
    for i, g in enumerate(np.asarray(labels[key]).tolist()):
        first.setdefault(int(g), i)
    out = ["| recording | class | " + "".join(f"{k} | " for k in extra)
           + " | ".join(f"{f} (dB)" for f in fams) + " | carries | above the next (dB) | "
           "windows | unshared lines: carries | " + " / ".join(fams) + " (dB) |",
           "|---" * (len(fams) + len(extra) + 7) + "|"]
    for r, a in zip(rows, alone):
        g = r["group"]
        if isinstance(g, tuple):  # (sim_id, SNR; -1e9 for clean)
            name = f"{int(g[0])}" + (f" at {g[1]:g} dB" if abs(g[1]) < 1e8 else "")
            g = int(g[0])
        else:
            name = str(g)
        i = first[g]
        ex = "".join(f"{float(labels[k][i]):g} | " for k in extra)
        hs = " | ".join(f"{r['heights'][f]:.2f}" for f in fams)
        out.append(f"| {name} | {r['class']} | {ex}{hs} | {r['carries']}"
                   f"{' (too short)' if r.get('short') else ''} | "
                   f"{r['margin_db']:.2f} | {r['windows']} | {a['carries']} | "
                   + " / ".join(f"{a['heights'][f]:.1f}" for f in fams) + " |")
    return "\n".join(out)


def lines_table(x: np.ndarray, labels: dict, data_dir: str, recordings: list[int], band_hz,
                harmonics: int) -> str:
    """Every line of the recordings named (``analysis.signatures.family_lines``, harmonics
    1 to twice ``harmonics``): its frequency, its height and the other families' lines it
    shares, a recording a column."""
    from brsbench.analysis.signatures import family_lines

    if "recording" not in labels:
        raise UserError("--lines names a real import's recordings; DATA_DIR has none")
    rates, freqs = label_frequencies(labels, data_dir)
    rec = np.asarray(labels["recording"]).astype(np.int64)
    cols = []
    top = min(10, 2 * harmonics)
    for r in recordings:
        idx = np.flatnonzero(rec == r)
        if not idx.size:
            raise UserError(f"--lines {r}: no such recording in {data_dir} (it holds "
                            f"{sorted(set(rec.tolist()))})")
        cols.append(family_lines(x[idx], float(rates[idx[0]]),
                                 {k: float(v[idx[0]]) for k, v in freqs.items()}, band_hz,
                                 top))
    comb = {1: "", 2: "2 BSF, "}
    keyed = [{(q["family"], q["comb"], q["k"]): q for q in c} for c in cols]
    order = list(dict.fromkeys(k for c in keyed for k in c))
    out = ["| line | " + " | ".join(f"{r}: Hz | {r}: dB" for r in recordings)
           + " | shares the search of |", "|---" * (2 * len(recordings) + 2) + "|"]
    for key in order:
        cells = " | ".join(f"{c[key]['hz']:.1f} | {c[key]['db']:.1f}"
                           + ("*" if c[key]["shared"] else "") if key in c else "- | -"
                           for c in keyed)
        shared = list(dict.fromkeys(x for c in keyed if key in c for x in c[key]["shared"]))
        out.append(f"| {key[0]} {comb[key[1]]}k={key[2]} | {cells} | "
                   f"{', '.join(shared) or '-'} |")
    return ("Each family's lines, harmonics 1-" + str(top) + ", height over the floor around "
            "each (dB); * marks a line that shares the search of another family's in that "
            "recording (the two within their 1 % searches, at its speed), present or not; the "
            "last column names the lines shared in any of them.\n\n" + "\n".join(out))


def _window_line(x: np.ndarray, labels: dict, data_dir: str) -> str:
    """The short-window note (``window_note``), as brsbench-predict gives it, or nothing."""
    rates, _ = label_frequencies(labels, data_dir)
    note = window_note(x.shape[-1], rates)
    return f" Note: {note}." if note else ""


def bound_lines(rows: list[dict]) -> str:
    present = [c for c in DIAGNOSE_CLASSES if any(r["class"] == c for r in rows)]
    if len(present) < 2:  # a balanced accuracy over one class is that class's recall
        return (f"- the recordings of a known condition are all {present[0]}: the envelope "
                "bound and the line reader's score, balanced over the classes, need two "
                "classes or more; each recording's family is in the table below")
    b = envelope_bound(rows, present)
    fmt = lambda d: ", ".join(f"{c} {d['recall'][c]:.2f}" for c in present)  # noqa: E731
    return (f"- the envelope reader's bound (each recording called by the family standing "
            f"highest, right where none stands out): balanced accuracy "
            f"**{b['balanced_accuracy']:.3f}** ({fmt(b)})\n"
            f"- line reader (those carrying none called healthy): "
            f"{b['reader']['balanced_accuracy']:.3f} ({fmt(b['reader'])})")


#: a record's git commit, as the bench writes it
COMMIT = re.compile(r"^[0-9a-f]{7,40}$")


def _board_run(path_json: str, data_manifest: dict) -> tuple[dict, np.ndarray, np.ndarray,
                                                              np.ndarray]:
    """One diagnose run of a board, checked as hostile: its record (``ResultRecord.read``)
    a ``diagnose`` / ``sim2real`` run scored on DATA_DIR (its test dataset's hash), its
    predictions (``score.read_table``, ``score.check_probabilities``) with integer
    recordings and classes. ``(record, recording, y_true, predicted)``."""
    from brsbench.models.record import ResultRecord
    from brsbench.models.score import check_probabilities, read_table

    rec = ResultRecord.read(path_json).to_dict()  # read once, every field the board reads typed
    where = path_json
    if rec["task"] != "diagnose" or rec["split"] != "sim2real":
        raise UserError(f"{where}: a {rec['task']} / {rec['split']} run; --board reads a "
                        "board's diagnose runs (<results>/diagnose/sim2real)")
    got, want = rec["test_dataset"]["dataset_hash"], data_manifest["dataset_hash"]
    if got != want:
        raise UserError(f"{where}: scored on the dataset {got}, and DATA_DIR is {want}; give "
                        "the import the board was scored on")
    if list(rec["class_names"]) != list(DIAGNOSE_CLASSES):
        raise UserError(f"{where}: class_names {rec['class_names']!r}, not the diagnose "
                        f"task's {DIAGNOSE_CLASSES}")
    pred_path = os.path.join(os.path.dirname(path_json), rec.get("predictions") or "")
    if not rec.get("predictions") or not os.path.isfile(pred_path):
        raise UserError(f"{where}: no predictions file beside it ({rec.get('predictions')!r}); "
                        "rerun the board's run, which writes them")
    t = read_table(pred_path)
    cols = {}
    for c in ("recording", "y_true"):
        v = np.asarray(t.get(c, []))
        if c not in t or v.dtype.kind not in "iu" and not (
                v.dtype.kind == "f" and np.isfinite(v).all() and (v == np.round(v)).all()):
            raise UserError(f"{pred_path}: column {c} must hold integers, got "
                            f"{v.dtype if c in t else 'no such column'}; give the board's "
                            "predictions")
        cols[c] = v.astype(np.int64)
    if not len(cols["y_true"]) or not np.isin(cols["y_true"], range(len(DIAGNOSE_CLASSES))).all():
        raise UserError(f"{pred_path}: y_true must be diagnose classes 0-"
                        f"{len(DIAGNOSE_CLASSES) - 1}, one a row, got "
                        f"{sorted(set(cols['y_true'].tolist()))[:5]}")
    proba = check_probabilities(t, DIAGNOSE_CLASSES, pred_path)
    # the windows its record says it scored, each once, and the score it says they gave
    if any(c not in t for c in ("sim_id", "window_index", "snr_db")):
        raise UserError(f"{pred_path}: no sim_id, window_index and snr_db columns, which key "
                        "its windows; give the board's predictions")
    keys = window_keys(t)
    if len(set(keys)) != len(keys):
        raise UserError(f"{pred_path}: {len(keys) - len(set(keys))} windows appear twice; give "
                        "the board's predictions, each window once")
    if rows_hash(t) != rec.get("test_rows_hash"):
        raise UserError(f"{pred_path}: its windows' hash {rows_hash(t)} is not its record's "
                        f"test_rows_hash {rec.get('test_rows_hash')!r}: not the windows the run "
                        "scored; give the run's own predictions")
    pred = proba.argmax(axis=1)
    said = rec["metrics"].get("balanced_accuracy")
    if isinstance(said, (int, float)) and abs(balanced_accuracy(cols["y_true"], pred)
                                              - said) > 1e-9:
        raise UserError(f"{pred_path}: its predictions score {balanced_accuracy(cols['y_true'], pred):.6f}"
                        f" and its record says {said:.6f}; give the run's own predictions")
    return rec, cols["recording"], cols["y_true"], pred


def board_table(board_dir: str, rows: list[dict], labels: dict, manifest: dict) -> str:
    """Each model's window recall in ``board_dir`` (``<model>/seed*.json`` and its
    predictions, the diagnose task), pooled over its seeds, by what the windows' recordings
    carry."""
    if "recording" not in labels:
        raise UserError("--board reads a real import's recordings; DATA_DIR has none")
    by_rec = {r["group"]: r for r in rows}
    kinds = ("own", "another", NONE)

    def kind(r):
        fam = r["carries"]
        return NONE if fam == NONE else ("own" if fam == r["class"] else "another")

    n_rec = Counter(kind(r) for r in rows if r["class"] in DIAGNOSE_CLASSES
                    and r["class"] != "healthy")
    out = ["| model | seeds | balanced accuracy | "
           + " | ".join(f"faulty windows, recordings carrying {k} ({n_rec[k]})" for k in kinds)
           + " | rig-shift validation | agrees with the envelope (no label read) |",
           "|---" * (len(kinds) + 5) + "|"]
    scores = []  # (real, validation, agreement) per model, for the rank correlations
    if not os.path.isdir(board_dir):
        raise UserError(f"--board {board_dir}: no such folder; give a board's diagnose folder "
                        "(<results>/diagnose/sim2real)")
    models = sorted(d for d in os.listdir(board_dir)
                    if os.path.isdir(os.path.join(board_dir, d)))
    commits: set = set()
    for m in models:
        files = sorted(f for f in os.listdir(os.path.join(board_dir, m))
                       if re.fullmatch(r"seed\d+\.json", f))
        hit, tot, bal, val = Counter(), Counter(), [], []
        agree = [0, 0]  # windows called the family their recording carries, of those carrying
        for f in files:
            rec, recs, y, pred = _board_run(os.path.join(board_dir, m, f), manifest)
            if isinstance(rec.get("git_commit"), str) and COMMIT.match(rec["git_commit"]):
                commits.add(rec["git_commit"][:7])
            bal.append(balanced_accuracy(y, pred))
            v = (rec.get("sim2real") or {}).get("validation", {}).get("balanced_accuracy")
            val.append(float(v) if isinstance(v, (int, float)) else math.nan)
            for rec_id, yi, pi in zip(recs.tolist(), y.tolist(), pred.tolist()):
                if by_rec.get(rec_id) is not None and by_rec[rec_id]["carries"] != NONE:
                    agree[0] += DIAGNOSE_CLASSES[pi] == by_rec[rec_id]["carries"]
                    agree[1] += 1
                r = by_rec.get(rec_id)
                if r is None or DIAGNOSE_CLASSES[yi] != r["class"]:
                    raise UserError(f"{board_dir}/{m}/{f}: recording {rec_id} (class {yi}) is "
                                    "not one of DATA_DIR's as it holds it; give the import the "
                                    "board was scored on")
                if r["class"] == "healthy":
                    continue
                tot[kind(r)] += 1
                hit[kind(r)] += pi == yi
        if not files:
            continue
        cells = " | ".join(f"{hit[k] / tot[k]:.2f}" if tot[k] else "-" for k in kinds)
        ag = agree[0] / agree[1] if agree[1] else math.nan
        vm = float(np.mean(val))
        scores.append((float(np.mean(bal)), vm, ag))
        out.append(f"| {m} | {len(files)} | {np.mean(bal):.2f} | {cells} | "
                   + " | ".join("-" if math.isnan(q) else f"{q:.2f}" for q in (vm, ag)) + " |")
    if len(out) == 2:
        raise UserError(f"--board {board_dir}: no model folder there holds a run (seed<N>.json); "
                        "give a board's diagnose folder (<results>/diagnose/sim2real)")
    made = (f"The runs' records name the commit{'s' if len(commits) > 1 else ''} "
            f"{', '.join(sorted(commits))}; each model's seeds pooled, the healthy recording "
            "left out of the three middle columns (it has no family of its own). Agrees with "
            "the envelope: the share of the windows, in the recordings that carry a family, "
            "that the model calls by it (what a user can read on a machine without labels).\n\n"
            if commits else "")
    return made + "\n".join(out) + "\n\n" + rank_line(scores)


def rank_line(scores: list[tuple[float, float, float]]) -> str:
    """How the two label-free readings rank the models against their real balanced accuracy
    (Spearman's rank correlation, over the models with both)."""
    from scipy.stats import spearmanr

    parts = []
    for name, i in (("agreement with the envelope", 2), ("rig-shift validation", 1)):
        pairs = [(s[0], s[i]) for s in scores if not math.isnan(s[i])]
        if len(pairs) < 3 or len({p[1] for p in pairs}) < 2 or len({p[0] for p in pairs}) < 2:
            parts.append(f"{name} -")
            continue
        rho = spearmanr([p[0] for p in pairs], [p[1] for p in pairs]).statistic
        parts.append(f"{name} {rho:.2f} ({len(pairs)} models)")
    return ("Rank correlation with the real balanced accuracy (Spearman): "
            + "; ".join(parts) + ".")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("data_dir", help="a dataset: a real import (brsbench-import) or synthetic")
    ap.add_argument("--band", type=float, nargs=2, default=ENVELOPE_BAND_HZ,
                    metavar=("LO", "HI"), help="the envelope's band, Hz (the models')")
    ap.add_argument("--threshold-db", type=float, default=STANDS_OUT_DB)
    ap.add_argument("--harmonics", type=int, default=HARMONICS)
    ap.add_argument("--channel", type=int, default=0)
    ap.add_argument("--board", help="a board's diagnose folder scored on DATA_DIR")
    ap.add_argument("--synthetic", help="a synthetic dataset: its simulations counted alike")
    ap.add_argument("--lines", help="recordings (comma-separated numbers) whose every line "
                    "is tabulated, with the lines two families share")
    ap.add_argument("--out", help="also write the report (markdown) here")
    args = ap.parse_args(argv)
    try:
        x, labels, manifest = read_windows(args.data_dir, args.channel)
        lines_text = None
        if args.lines is not None:
            items = args.lines.split(",")
            if not all(re.fullmatch(r"[0-9]+", v.strip()) for v in items):
                raise UserError(f"--lines {args.lines!r}: give recording numbers separated "
                                "by commas (--lines 197,198)")
            lines = [int(v) for v in items]
            lines_text = (f"## Every line of {', '.join(map(str, lines))}\n\n"
                          + lines_table(x, labels, args.data_dir, lines, tuple(args.band),
                                        args.harmonics))
        rows, alone = signatures(x, labels, args.data_dir, tuple(args.band), args.harmonics,
                                 args.threshold_db)
        scored = any(r["class"] in DIAGNOSE_CLASSES for r in rows)
        parts = [f"# What each recording's envelope carries: `{args.data_dir}`",
                 f"Band {args.band[0]:g}-{args.band[1]:g} Hz (cut to 98 % of Nyquist), "
                 f"harmonics 1-{args.harmonics} of BPFO, BPFI, and BSF or 2 BSF (the higher), "
                 f"each line looked for within 1 % of its frequency, a family standing out at "
                 f"{args.threshold_db:g} dB over its floor (`python scripts/signatures.py "
                 f"{' '.join(argv if argv is not None else sys.argv[1:])}`)."
                 + _window_line(x, labels, args.data_dir),
                 "## Recordings of each class by the family they carry", counts_table(rows)
                 + short_line(rows),
                 bound_lines(rows) if scored
                 else "(no recording of a known condition: nothing to score)",
                 "## Read on the lines no other family shares",
                 "Some harmonics of two families lie within each other's 1 % search (which "
                 "ones is the bearing's geometry: on the 6205, 3 BPFO and 2 BPFI, 2 BPFO and "
                 "3 BSF; `--lines` names them): there a strong family lifts another's "
                 "reading. Here each family is read on its first harmonics, up to "
                 f"{args.harmonics}, that no other family's line shares, present or not "
                 "(docs/model.md section 23): a check beside the reading above, not in its "
                 "place.", counts_table(alone) + short_line(alone)]
        if scored:
            parts.append(bound_lines(alone))
        if args.board:
            parts += [f"## The board `{args.board}`: faulty windows called right, by what "
                      "their recordings carry", board_table(args.board, rows, labels, manifest)]
        if args.synthetic:
            sx, slabels, _ = read_windows(args.synthetic, args.channel)
            srows, salone = signatures(sx, slabels, args.synthetic, tuple(args.band),
                                       args.harmonics, args.threshold_db)
            parts += [f"## The synthetic set `{args.synthetic}`: simulations of each class by "
                      "the family they carry", counts_table(srows) + short_line(srows),
                      "Read on the lines no other family shares:", counts_table(salone)]
        parts += ["## Each recording", recordings_table(rows, alone, labels)]
        if lines_text:
            parts.append(lines_text)
        text = "\n\n".join(parts) + "\n"
        if args.out:  # whole or not at all
            os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
            write_text_atomic(args.out, text)
    except (*USER_ERRORS, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(text, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
