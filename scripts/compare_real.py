"""The CWRU rig preset against the real CWRU drive-end recordings (README "The CWRU rig").

    python scripts/compare_real.py [--preset cwru] [--cwru ../shared/data/cwru]
                                   [--out docs/results/compare_real]

Generates the preset's dataset (``brsbench-generate dataset=<preset>``) into a temporary
folder, reads back each simulation's record, and summarises every record (real or simulated)
the same way (``brsbench.analysis.realism``): window RMS and kurtosis, band energy shares,
the envelope lines at FTF, BSF and 2BSF, the strongest line above 1 kHz. Beside them, the
paper's model on the same rotor (rigid housings, the journal's acceleration, eq. 1, no
measurement chain) at the same speeds. Prints the table and writes it, with a figure of real
and simulated spectra side by side, under ``--out``. Nothing here is fitted to the real
recordings: the preset's ranges come from the rig's description (conf/dataset/cwru.yaml).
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

from brsbench.analysis.realism import compare, markdown, record_summary
from brsbench.analysis.spectra import resample
from brsbench.datasets.cwru import load_recording, recordings
from brsbench.datasets.write import write_dataset
from brsbench.generator import characteristic_frequencies, get_bearing, simulate_batch

FS = 12000.0
CONDITIONS = {0.0: "healthy", 0.1778: "0.007 in", 0.3556: "0.014 in", 0.5334: "0.021 in",
              0.7112: "0.028 in"}


def _compose(preset: str, out_dir: str) -> dict:
    from hydra import compose, initialize_config_module
    from omegaconf import OmegaConf

    from brsbench.config import register_configs

    register_configs()
    with initialize_config_module(config_module="brsbench.conf", version_base="1.3"):
        cfg = compose(config_name="generate", overrides=[f"dataset={preset}",
                                                         f"out_dir={out_dir}", "progress=false"])
    return OmegaConf.to_container(cfg, resolve=True)


def real_summaries(src: str, segment: int) -> tuple[dict, dict]:
    """Summaries of the 12 kHz drive-end ball files and of the healthy 97 (48 kHz, resampled
    to 12 kHz), cut into records of ``segment`` samples (a simulation's length), by
    condition; and one file per condition for the figure."""
    brg = get_bearing("6205")
    out, examples = {}, {}
    for rec in recordings("healthy") + recordings("ball", 12000.0):
        x, fs = load_recording(src, rec.number)
        x = resample(x, fs, FS)
        cond = CONDITIONS[rec.defect_mm] if rec.condition == "ball" else "healthy"
        freqs = characteristic_frequencies(brg, rec.rpm)
        for k in range(x.size // segment):  # records as long as a simulation's
            out.setdefault(cond, []).append(
                record_summary(x[k * segment:(k + 1) * segment], FS, freqs))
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
    brg = get_bearing(cfg["rotor"]["rear_bearing"])
    out, examples = {}, {}
    for sim_id, rows in table.sort_values(["sim_id", "window_index"]).groupby("sim_id"):
        x = np.concatenate(rows[channel].to_numpy()).astype(np.float64)
        first = rows.iloc[0]
        cond = CONDITIONS.get(round(first.defect_mm, 4), f"{first.defect_mm:g} mm")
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
                                            ("rig preset (cwru), acc_yh4", sim))):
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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--preset", default="cwru")
    ap.add_argument("--cwru", default=os.path.join(os.path.dirname(__file__), "..", "..",
                                                   "shared", "data", "cwru"))
    ap.add_argument("--out", default="docs/results/compare_real")
    args = ap.parse_args(argv)
    if not os.path.isdir(args.cwru):
        print(f"no CWRU recordings at {args.cwru}; pass --cwru DIR", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        cfg = _compose(args.preset, os.path.join(tmp, "ds"))
        sim, sim_examples, seconds = preset_summaries(cfg)
    segment = int(round(cfg["duration_s"] * FS)) // cfg["window"] * cfg["window"]
    real, real_examples = real_summaries(args.cwru, segment)
    paper = paper_model_summaries(cfg)
    rows = compare(real, {"rig preset": sim, "paper model": paper})
    table = markdown(rows, ["rig preset", "paper model"])
    counts = {s: {m: sum(r.get(f"{s} inside") == m for r in rows)
                  for m in ("in", "overlaps", "out")} for s in ("rig preset", "paper model")}
    def tops(by_cond):  # the strongest lines above 1 kHz, to 10 Hz, with their counts
        out = {}
        for c, v in by_cond.items():
            vals, n = np.unique(np.round([s["top_line_hz"] for s in v], -1), return_counts=True)
            out[c] = ", ".join(f"{x:.0f} Hz x{k}" for x, k in
                               sorted(zip(vals, n), key=lambda t: -t[1])[:3])
        return "; ".join(f"{c}: {t}" for c, t in out.items())

    text = "\n".join([
        f"# The `{args.preset}` preset against the real CWRU drive-end recordings", "",
        f"Real: the 12 kHz drive-end ball files and the healthy 97 (48 kHz, resampled), cut "
        f"into records of {segment} samples, a simulation's length "
        f"({sum(len(v) for v in real.values())} records); per condition the median over "
        "records [min, max]. Rig preset: "
        f"{sum(len(v) for v in sim.values())} simulations ({seconds:.0f} s to generate); paper "
        "model: the same rotor with rigid housings, the journal's acceleration, eq. 1 and no "
        "measurement chain. 'in': the median lies within the real records' range; 'overlaps': "
        "it does not, but the two ranges overlap; 'out': they are disjoint.", "",
        table, "",
        "Cells in / overlapping / out of the real range: " + "; ".join(
            f"{s} {c['in']} / {c['overlaps']} / {c['out']}" for s, c in counts.items())
        + f" (of {len(rows)}).", "",
        "Strongest line above 1 kHz (the three most common per condition, records counted):",
        "", f"- real: {tops(real)}", f"- rig preset: {tops(sim)}",
        f"- paper model: {tops(paper)}", ""])
    print(text)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "README.md"), "w") as fh:
        fh.write(text)
    figure(real_examples, sim_examples, os.path.join(args.out, "spectra.png"))
    print(f"wrote {args.out}/README.md and {args.out}/spectra.png")
    return 0 if math.isfinite(seconds) else 1


if __name__ == "__main__":
    sys.exit(main())
