"""The CWRU rig preset against the real CWRU drive-end recordings (README "The CWRU rig").

    python scripts/compare_real.py [--preset cwru] [--before cwru_edge] [--fan-end cwru_fe]
                                   [--draws N] [--cwru ../shared/data/cwru]
                                   [--out docs/results/compare_real]

Generates the preset's dataset (``brsbench-generate dataset=<preset>``) into a temporary
folder, reads back each simulation's record, and summarises every record (real or simulated)
the same way (``brsbench.analysis.realism``): window RMS and kurtosis, band energy shares,
the envelope lines at FTF, BSF and 2BSF, the strongest line above 1 kHz. Beside them, the
paper's model on the same rotor (rigid housings, the journal's acceleration, eq. 1, no
measurement chain) at the same speeds. Prints the table and writes it, with a figure of real
and simulated spectra side by side, under ``--out``. Nothing here is fitted to the real
recordings: the preset's ranges come from the rig's description (conf/dataset/cwru.yaml).
``--fan-end`` adds the fan-end rows (``FE ...``): the fan-end ball files 282-293 and 97 at
the fan-end accelerometer against the fan-end preset (conf/dataset/cwru_fe.yaml), their lines
the 6203's; ``--fan-end none`` leaves them out. ``--draws N`` sets each preset's ``sweep.n_draws``
(its Latin-hypercube draws of the drawn keys, each drawing the randomised keys anew, times the
preset's classes: the simulations) instead of its own count: the comparison asks what the
preset's ranges reach, and more draws estimate its percentiles, and its tails, better; a
preset whose sweep is a grid has no draws, and is refused.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time

import numpy as np
import pyarrow.dataset as pads

from brsbench.analysis.realism import LEVEL, QUANTITIES, compare, markdown, record_summary
from brsbench.analysis.spectra import resample
from brsbench.datasets.cwru import load_recording, recordings
from brsbench.datasets.write import write_dataset
from brsbench.generator import characteristic_frequencies, get_bearing, simulate_batch

FS = 12000.0
CONDITIONS = {0.0: "healthy", 0.1778: "0.007 in", 0.3556: "0.014 in", 0.5334: "0.021 in",
              0.7112: "0.028 in"}


def _compose(preset: str, out_dir: str, draws: int | None = None) -> dict:
    from hydra import compose, initialize_config_module
    from omegaconf import OmegaConf

    from brsbench.config import register_configs

    register_configs()
    with initialize_config_module(config_module="brsbench.conf", version_base="1.3"):
        cfg = compose(config_name="generate", overrides=[
            f"dataset={preset}", f"out_dir={out_dir}", "progress=false",
            *([f"sweep.n_draws={draws}"] if draws else [])])
    return OmegaConf.to_container(cfg, resolve=True)


#: a race fault's condition: its race and its width
RACES = {"inner_race": "inner", "outer_race": "outer"}


def condition_name(location: str, defect_mm: float) -> str:
    """``healthy``, ``0.014 in`` (a ball defect) or ``inner 0.014 in`` (a race defect)."""
    size = CONDITIONS.get(round(defect_mm, 4), f"{defect_mm:g} mm")
    if location in ("none", "healthy") or defect_mm == 0:
        return "healthy"
    return size if location == "ball" else f"{location} {size}"


def real_summaries(src: str, segment: int, end: str = "DE") -> tuple[dict, dict]:
    """Summaries of the 12 kHz drive-end ball, inner- and outer-race files and of the healthy
    97 (48 kHz, resampled to 12 kHz), cut into records of ``segment`` samples (a simulation's
    length), by condition; and one file per ball condition for the figure. ``end="FE"``: the
    fan-end ball files and 97, at the fan-end accelerometer, with the 6203's lines."""
    brg = get_bearing("6205" if end == "DE" else "6203")
    out, examples = {}, {}
    for rec in (recordings("healthy") + recordings("ball", 12000.0, defect_end=end)
                + recordings("inner_race", 12000.0, defect_end=end)
                + recordings("outer_race", 12000.0, defect_end=end)):
        x, fs = load_recording(src, rec.number, end)
        x = resample(x, fs, FS)
        cond = condition_name(RACES.get(rec.condition, rec.condition), rec.defect_mm)
        freqs = characteristic_frequencies(brg, rec.rpm)
        for k in range(x.size // segment):  # records as long as a simulation's
            out.setdefault(cond, []).append(
                record_summary(x[k * segment:(k + 1) * segment], FS, freqs))
        if rec.condition in ("healthy", "ball"):
            examples.setdefault(cond, x)
    return out, examples


def preset_summaries(cfg: dict) -> tuple[dict, dict, float]:
    """Generate the preset and summarise each simulation's record by condition."""
    t0 = time.perf_counter()
    report = write_dataset(cfg)
    seconds = time.perf_counter() - t0
    table = pads.dataset(os.path.join(cfg["out_dir"], "data")).to_table().to_pandas()
    table = table[np.isinf(table.snr_db)] if np.isinf(table.snr_db).any() else table
    channel = cfg["channels"][0]
    brg = get_bearing(cfg["rotor"][f"{cfg['rotor']['defect_bearing']}_bearing"])
    out, examples = {}, {}
    for sim_id, rows in table.sort_values(["sim_id", "window_index"]).groupby("sim_id"):
        x = np.concatenate(rows[channel].to_numpy()).astype(np.float64)
        first = rows.iloc[0]
        location = first.defect_location if "defect_location" in rows else (
            "ball" if first.defect else "none")
        cond = condition_name(location, first.defect_mm)
        out.setdefault(cond, []).append(
            record_summary(x, FS, characteristic_frequencies(brg, first.speed_actual_rpm)))
        examples.setdefault(cond, x)
    assert report.complete
    return out, examples, seconds


def paper_model_summaries(cfg: dict, n_per_class: int = 4) -> dict:
    """The paper's model on the preset's rotor: rigid housings, the journal's vertical
    acceleration, eq. 1, no measurement chain, at speeds across the preset's range."""
    rotor = {**cfg["rotor"], "flexible_housings": False}
    brg = get_bearing(rotor["rear_bearing"])
    speeds = np.linspace(cfg["sweep"]["speed_rpm"][0], cfg["sweep"]["speed_rpm"][-1],
                         n_per_class)
    cases = [dict(speed_rpm=float(s), defect_mm=d, clearance_um=5.0, seed=i)
             for d in CONDITIONS for i, s in enumerate(speeds)]
    sims = simulate_batch(cases, duration_s=cfg["duration_s"], settle_s=cfg["settle_s"],
                          sample_rate_hz=FS, oversample=cfg["oversample"], channels=["acc_y4"],
                          rotor=rotor)
    out = {}
    for case, sim in zip(cases, sims):
        freqs = characteristic_frequencies(brg, case["speed_rpm"])
        out.setdefault(CONDITIONS[case["defect_mm"]], []).append(
            record_summary(sim.signals[0].astype(np.float64), FS, freqs))
    return out


def figure(real: dict, sim: dict, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy.signal import welch

    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, (title, examples) in zip(axes, (("real CWRU, drive-end accelerometer", real),
                                            ("rig preset, acc_yh4", sim))):
        for cond in CONDITIONS.values():
            if cond in examples:
                f, p = welch(examples[cond], FS, nperseg=2048)
                ax.semilogy(f, p, lw=0.8, label=cond)
        ax.set_title(title)
        ax.set_xlabel("frequency (Hz)")
        ax.set_xlim(0, FS / 2)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("PSD ((m/s$^2$)$^2$/Hz)")
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def _counts(rows: list, source: str, select) -> dict:
    picked = [r for r in rows if select(r) and f"{source} inside" in r]
    return {m: sum(r[f"{source} inside"] == m for r in picked) for m in ("in", "overlaps", "out")}


def _ball_kurtosis(by_cond: dict) -> float:
    """The median window kurtosis over a source's ball-defect records."""
    vals = [s["kurtosis"] for c, v in by_cond.items() if c in CONDITIONS.values()
            and c != "healthy" for s in v]
    return float(np.median(vals)) if vals else math.nan


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--preset", default="cwru")
    ap.add_argument("--before", default="cwru_edge",
                    help="the preset to show beside it (the previous one); 'none' for none")
    ap.add_argument("--fan-end", default="cwru_fe",
                    help="the fan-end preset of the FE rows (the fan-end files); 'none' for none")
    ap.add_argument("--cwru", default=os.path.join(os.path.dirname(__file__), "..", "..",
                                                   "shared", "data", "cwru"))
    ap.add_argument("--draws", type=int, default=None,
                    help="draws of each preset's randomisation (sweep.n_draws; default the "
                         "preset's own): more estimate its percentiles and its tails better")
    ap.add_argument("--out", default="docs/results/compare_real")
    args = ap.parse_args(argv)
    if args.draws is not None and args.draws < 1:
        ap.error(f"--draws {args.draws}: give a whole number of draws of 1 or more")
    if not os.path.isdir(args.cwru):
        print(f"no CWRU recordings at {args.cwru}; pass --cwru DIR", file=sys.stderr)
        return 2
    presets = {f"{args.preset}": args.preset}
    if args.before != "none":
        presets = {f"before: {args.before}": args.before, **presets}
    fan = {} if args.fan_end == "none" else {f"fan end: {args.fan_end}": args.fan_end}
    sources, examples, seconds, n_sims = {}, {}, {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for label, name in {**presets, **fan}.items():
            c = _compose(name, os.path.join(tmp, name), args.draws)
            if args.draws is not None and not c["sweep"]["drawn"]:
                ap.error(f"--draws {args.draws}: preset {name}'s sweep is a grid (sweep.drawn is "
                         "empty), it has no draws to set; leave --draws out, or compare presets "
                         "that draw their points")
            sources[label], examples[label], seconds[label] = preset_summaries(c)
            n_sims[label] = sum(len(v) for v in sources[label].values())
            if label in presets:
                cfg = c
    segment = int(round(cfg["duration_s"] * FS)) // cfg["window"] * cfg["window"]
    real, real_examples = real_summaries(args.cwru, segment)
    fan_sources = {label: sources.pop(label) for label in fan}
    sources["paper model"] = paper_model_summaries(cfg)
    rows = compare(real, sources)
    names = list(sources)
    fan_real = {}
    if fan:  # the fan-end rows: real fan-end files against the fan-end preset, FE-prefixed
        fan_real, _ = real_summaries(args.cwru, segment, end="FE")
        for row in compare(fan_real, fan_sources):
            rows.append({**row, "condition": f"FE {row['condition']}"})
        names += list(fan_sources)
        sources.update(fan_sources)
    rows.sort(key=lambda r: QUANTITIES.index(r["quantity"]))  # each quantity's rows together
    table = markdown(rows, names)
    ball = set(CONDITIONS.values())
    groups = {
        "ball conditions, the 10 quantities beside the level (50 cells)":
            lambda r: r["condition"] in ball and r["quantity"] != LEVEL,
        "level re healthy, ball conditions (5 cells)":
            lambda r: r["condition"] in ball and r["quantity"] == LEVEL,
        "race conditions, every quantity":
            lambda r: r["condition"] not in ball and not r["condition"].startswith("FE "),
    }
    if fan:
        groups["fan-end ball conditions and healthy at the fan end, every quantity"] = (
            lambda r: r["condition"].startswith("FE "))

    def tops(by_cond):  # the strongest lines above 1 kHz, to 10 Hz, with their counts
        out = {}
        for c, v in by_cond.items():
            vals, n = np.unique(np.round([s["top_line_hz"] for s in v], -1), return_counts=True)
            out[c] = ", ".join(f"{x:.0f} Hz x{k}" for x, k in
                               sorted(zip(vals, n), key=lambda t: -t[1])[:3])
        return "; ".join(f"{c}: {t}" for c, t in out.items())

    count_lines = []
    for group, select in groups.items():
        parts = []
        for name in names:
            c = _counts(rows, name, select)
            if sum(c.values()):
                parts.append(f"{name} {c['in']} / {c['overlaps']} / {c['out']}")
        count_lines.append(f"- {group}: " + "; ".join(parts))
    kurt = "; ".join(f"{name} {_ball_kurtosis(sources[name]):.1f}" for name in names
                     if name not in fan)
    if fan:
        kurt += f"; at the fan end: real {_ball_kurtosis(fan_real):.1f}, " + ", ".join(
            f"{fan[name]} {_ball_kurtosis(sources[name]):.1f}" for name in fan)
    gen = "; ".join(f"{label}: {n_sims[label]} simulations, {seconds[label]:.0f} s to generate"
                    for label in {**presets, **fan})
    if args.draws is not None:
        gen += (f"; each preset drawn {args.draws} times (--draws {args.draws}) instead of its "
                "own count")
    fan_text = (f" Rows `FE ...`: the 12 kHz fan-end ball files 282-293 and 97, at the fan-end "
                f"accelerometer, against the fan-end preset `{args.fan_end}` (its sensor on the "
                "fan-end housing, acc_yh2), the lines the 6203's; level re healthy is re 97 at "
                "the fan end." if fan else "")
    text = "\n".join([
        f"# The `{args.preset}` preset against the real CWRU drive-end recordings", "",
        f"Real: the 12 kHz drive-end ball, inner-race and outer-race files and the healthy 97 "
        f"(48 kHz, resampled), cut into records of {segment} samples, a simulation's length "
        f"({sum(len(v) for v in real.values())} records); per condition the median over "
        f"records [min, max]. Simulated ({gen}); paper model: the same rotor with rigid "
        "housings, the journal's acceleration, eq. 1 and no measurement chain (ball defects "
        "only). Each simulated cell gives the median over simulations [the central 90 %: the "
        "5th to 95th percentile]. 'in': the real median lies within the central 90 % (the "
        "randomisation covers the real machine); 'overlaps': it does not, but the simulated "
        "and real ranges overlap; 'out': they are disjoint. Nothing is fitted to the real "
        "records: the ranges are argued in conf/dataset/cwru.yaml and docs/model.md."
        + fan_text, "",
        table, "",
        "Cells in / overlapping / out:", "", *count_lines, "",
        f"Median window kurtosis over the ball-defect records: real "
        f"{_ball_kurtosis(real):.1f}; {kurt}.", "",
        "Strongest line above 1 kHz (the three most common per condition, records counted):",
        "", f"- real: {tops(real)}",
        *([f"- real, fan end: {tops(fan_real)}"] if fan else []),
        *[f"- {name}: {tops(sources[name])}" for name in names], ""])
    print(text)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "README.md"), "w") as fh:
        fh.write(text)
    last = list(presets)[-1]
    figure(real_examples, examples[last], os.path.join(args.out, "spectra.png"))
    print(f"wrote {args.out}/README.md and {args.out}/spectra.png")
    return 0 if all(math.isfinite(v) for v in seconds.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
