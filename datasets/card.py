"""The dataset card: ``README.md`` beside the shards, with YAML metadata for the Hub's loader."""

from __future__ import annotations

from collections import Counter

import pyarrow.parquet as pq
import yaml

from . import shards as S
from .schema import LABELS, LOCATION_COLUMN
from .sweep import label_column
from .stats import STATS, card_table

_COUNT_COLUMNS = ["sim_id", "defect_mm", "speed_rpm", "clearance_um", "snr_db"]


def located(manifest: dict) -> bool:
    """Whether a dataset's rows carry a ``defect_location`` column: its sweep places defects
    beyond the ball (the config then holds ``sweep.defect_location``)."""
    return "defect_location" in manifest["config"].get("sweep", {})


def _counts(loc: S.Location, manifest: dict) -> tuple[Counter, Counter, Counter, Counter]:
    """Windows and simulations per defect size (and location, where the sweep places
    defects beyond the ball), and per (speed, clearance, SNR)."""
    windows, cond_w = Counter(), Counter()
    sims, cond_s = set(), set()
    cols = _COUNT_COLUMNS + ([LOCATION_COLUMN] if located(manifest) else [])
    for shard in manifest["shards"]:
        with loc.fs.open_input_file(loc.path(shard["file"])) as f:
            t = pq.read_table(f, columns=cols).to_pydict()
        where = t.get(LOCATION_COLUMN)
        for i, (sid, d, sp, cl, snr) in enumerate(zip(*(t[c] for c in _COUNT_COLUMNS))):
            if where is not None:
                d = (d, where[i])
            windows[d] += 1
            cond_w[(sp, cl, snr)] += 1
            sims.add((d, sid))
            cond_s.add(((sp, cl, snr), sid))
    return windows, Counter(d for d, _ in sims), cond_w, Counter(k for k, _ in cond_s)


def _fmt(x: float) -> str:
    return "inf" if x == float("inf") else f"{x:g}"


READ_IT = ("Read it with `brsbench.datasets.open_dataset(path)` (checks the schema and the "
           "shards), `pyarrow.dataset.dataset(path + '/data')`, polars, duckdb or "
           "`datasets.load_dataset('parquet', data_files=path + '/data/*.parquet')`.")


def skeleton(manifest: dict, title: str, tags: list[str], intro: list[str], made: list[str],
             sections: list[str], columns: list[tuple[str, str, str]],
             default_command: str) -> str:
    """The card every producer writes: YAML metadata for the Hub's loader, the title, the
    producer's ``intro``, how it was made (the command, then ``made``), the producer's
    ``sections``, the columns (the channels and extra labels the producer names in
    ``columns``, between which the fixed labels of LABELS stand) and how to read it.
    ``columns``: (column, type, meaning) rows; a row ``("*", "", "")`` marks where LABELS go."""
    meta = {
        "configs": [{"config_name": "default",
                     "data_files": [{"split": "train", "path": f"{S.DATA_DIR}/*.parquet"}]}],
        "license": "mit",
        "tags": tags,
        "brsbench": {k: manifest[k] for k in ("name", "dataset_hash", "schema_version",
                                              "generator_version", "n_shards", "rows",
                                              "simulations")},
    }
    lines = ["---", yaml.safe_dump(meta, sort_keys=False).rstrip(), "---", "",
             f"# {title}", "", *intro, "", "## How it was made", "", "```bash",
             manifest.get("command") or default_command, "```", *made, *sections]
    lines += ["", "## Columns", "", "| column | type | meaning |", "|---|---|---|"]
    for name, typ, desc in columns:
        if name == "*":
            lines += [f"| `{n}` | {t} | {d} |" for n, t, d in LABELS]
        else:
            lines.append(f"| `{name}` | {typ} | {desc} |")
    lines += ["", READ_IT, ""]
    return "\n".join(lines)


def render(manifest: dict, counts, summary: dict | None = None) -> str:
    windows, sims, cond_w, cond_s = counts
    cfg = manifest["config"]
    intro = [
        "Synthetic vibration of a bearing-rotor system with a "
        + (f"defect on {', '.join(cfg['sweep']['defect_location'])} (column "
           "`defect_location`)" if located(manifest) else "ball defect") + ", from the "
        "brsbench simulator (the five-mass nonlinear model of Wang et al., *Nonlinear "
        "Vibration Analysis of Bearing-Rotor Systems with Ball Defects Considering "
        "Time-Varying Displacement Excitation*). Each row is one window of "
        f"{cfg['window']} samples at {cfg['sample_rate_hz']:g} Hz of the channels "
        f"{', '.join('`' + c + '`' for c in cfg['channels'])}, with its labels. Rows of one "
        "clean simulation share a `sim_id` (also across SNRs): split by it, never by row.",
        "",
        f"- {manifest['rows']} windows from {manifest['simulations']} simulations in "
        f"{manifest['n_shards']} shards; dataset hash `{manifest['dataset_hash']}`, schema "
        f"{manifest['schema_version']}, brsbench {manifest['generator_version']}.",
        f"- Defective bearing: the {cfg['rotor']['defect_bearing']} one "
        f"(front {cfg['rotor']['front_bearing']}, rear {cfg['rotor']['rear_bearing']}).",
        f"- Realism: speed fluctuation {cfg['noise']['speed_fluctuation_pct']:g} %, ball "
        f"slip up to {cfg['noise']['slip_pct']:g} %"
        + (" (off)." if not (cfg['noise']['speed_fluctuation_pct'] or cfg['noise']['slip_pct'])
           else " (on: see `speed_actual_rpm` and `slip_pct`).")]
    made = ["", "<details><summary>Resolved config</summary>", "", "```yaml",
            yaml.safe_dump(cfg, sort_keys=False).rstrip(), "```", "", "</details>"]
    sections = ["", "## Counts per class", "", *class_table(windows, sims)]
    sections += ["", "## Counts per condition", "",
                 "| speed_rpm | clearance_um | snr_db | simulations | windows |",
                 "|---|---|---|---|---|"]
    for key in sorted(cond_w):
        sp, cl, snr = key
        sections.append(f"| {_fmt(sp)} | {_fmt(cl)} | {_fmt(snr)} | {cond_s[key]} | "
                        f"{cond_w[key]} |")
    if summary is not None:
        sections += ["", "## Signal statistics", "",
                     "Means over windows per defect size and SNR (pooled over speeds and "
                     "clearances); RMS in the channel's SI unit, kurtosis 3 for a Gaussian, the "
                     "envelope-spectrum amplitude at fb (2-10 kHz band). Every condition group, "
                     "with skewness, crest factor, peak-to-peak, band energies and the fs, fc "
                     f"and fb lines, is in `{STATS}` (`brsbench-stats summarize`); "
                     f"`brsbench-stats compare {STATS} <other dataset>` lists what moved.", "",
                     *card_table(summary)]
    columns = [(c, f"list<float32>[{cfg['window']}]", "signal, SI units (m, m/s or m/s^2 by "
                "prefix)") for c in cfg["channels"]]
    columns.append(("*", "", ""))
    if located(manifest):
        columns.append((LOCATION_COLUMN, "string", "where the defect is: none (healthy), ball, "
                        "inner or outer (race)"))
    columns += [(label_column(r["key"]), "double", f"`{r['key']}` of this simulation, drawn "
                 f"{'log-uniformly' if r.get('scale') == 'log' else 'uniformly'} in "
                 f"[{r['low']:g}, {r['high']:g}]"
                 + (f", at the same quantile as the other keys of group `{r['group']}`"
                    if r.get("group") else "")) for r in cfg.get("randomize", [])]
    return skeleton(manifest, f"brsbench dataset `{manifest['name']}`",
                    ["vibration", "bearing", "fault-diagnosis", "synthetic", "brsbench"],
                    intro, made, sections, columns,
                    "brsbench.datasets.write_dataset(...)  # from Python")


def class_table(windows: Counter, sims: Counter) -> list[str]:
    """Simulations and windows per defect size, or per size and location where the counts
    are keyed by ``(defect_mm, defect_location)``."""
    if any(isinstance(k, tuple) for k in windows):
        lines = ["| defect_mm | defect_location | simulations | windows |", "|---|---|---|---|"]
        for d, where in sorted(windows):
            lines.append(f"| {_fmt(d)}{' (healthy)' if d == 0 else ''} | {where} | "
                         f"{sims[(d, where)]} | {windows[(d, where)]} |")
        return lines
    lines = ["| defect_mm | simulations | windows |", "|---|---|---|"]
    for d in sorted(windows):
        lines.append(f"| {_fmt(d)}{' (healthy)' if d == 0 else ''} | {sims[d]} | {windows[d]} |")
    return lines


def write_card(loc: S.Location, manifest: dict, summary: dict | None = None) -> str:
    """Write README.md beside the shards (with the signal statistics of ``summary``, from
    ``brsbench.datasets.stats``); returns the per-class count table, for printing."""
    counts = _counts(loc, manifest)
    S.write_bytes_atomic(loc, loc.path(S.CARD), render(manifest, counts, summary).encode())
    return "\n".join(class_table(counts[0], counts[1]))
