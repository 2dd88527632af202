"""The source paper's figure 4 and table 2, made with this simulator.

Figure 4: the time and frequency response of the rear bearing for ball defects of 0.15, 0.3
and 0.6 mm at 4000 rpm. Table 2: at 6000 rpm, the shaft, cage and ball-defect frequencies by
the formulas (docs/model.md section 3), as simulated here (peaks of the velocity and envelope
spectra), and the paper's own theory, simulation and experiment columns beside them.
``brsbench-paper out_dir=DIR`` writes ``figure4.png``, ``figure4.md``, ``table2.md`` and
``table2.csv``.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from brsbench.errors import UserError
from brsbench.files import atomic_path, write_text_atomic
from brsbench.generator import simulate

from .spectra import (ENVELOPE_BAND_HZ, amplitude_spectrum, envelope_spectrum, line_prominence,
                      peak_near, refined_peak, time_statistics)

#: The paper's table 2 (6000 rpm, Hz); None where the paper gives no number.
PAPER_TABLE2 = {
    "fs": {"theory": 100.0, "simulation": None, "experiment": 100.22},
    "fc": {"theory": 42.36, "simulation": 42.74, "experiment": 43.15},
    "fb": {"theory": 673.63, "simulation": 671.49, "experiment": 674.03},
}
FIGURE4_SIZES_MM = (0.15, 0.3, 0.6)


def table2(duration_s: float = 4.0, defect_mm: float = 0.15, seed: int = 0,
           **simulate_kwargs: Any) -> list[dict]:
    """Rows fs, fc, fb at 6000 rpm: ours (theory, simulated peak) and the paper's columns.

    The simulated fs is the velocity spectrum's peak (``vel_y4``) near the shaft frequency;
    fc and fb are the envelope spectrum's peaks (``acc_y4``, band-passed 2-10 kHz) near the
    formulas' values, each refined between bins (``duration_s`` sets the bin, 0.25 Hz at 4 s).
    """
    sim = simulate(speed_rpm=6000.0, defect_mm=defect_mm, duration_s=duration_s, seed=seed,
                   channels=["vel_y4", "acc_y4"], **simulate_kwargs)
    rate = sim.sample_rate_hz
    theory = sim.frequencies
    fv, av = amplitude_spectrum(sim["vel_y4"], rate)
    fe, ae = envelope_spectrum(sim["acc_y4"], rate, ENVELOPE_BAND_HZ)
    found = {"fs": refined_peak(fv, av, theory["fs"])[0],
             "fc": refined_peak(fe, ae, theory["fc"])[0],
             "fb": refined_peak(fe, ae, theory["fb"])[0]}
    rows = []
    for key in ("fs", "fc", "fb"):
        p = PAPER_TABLE2[key]
        rows.append({"frequency": key, "theory_hz": theory[key], "simulated_hz": found[key],
                     "paper_theory_hz": p["theory"], "paper_simulation_hz": p["simulation"],
                     "paper_experiment_hz": p["experiment"],
                     "simulated_vs_theory_pct": 100 * (found[key] / theory[key] - 1),
                     "simulated_vs_experiment_pct": 100 * (found[key] / p["experiment"] - 1)})
    return rows


def table2_markdown(rows: list[dict]) -> str:
    def cell(v):
        return "-" if v is None else f"{v:.2f}"

    lines = ["| Hz | theory (ours) | simulated (ours) | paper theory | paper simulation | "
             "paper experiment | ours sim. vs experiment |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['frequency']} | {cell(r['theory_hz'])} | {cell(r['simulated_hz'])} | "
                     f"{cell(r['paper_theory_hz'])} | {cell(r['paper_simulation_hz'])} | "
                     f"{cell(r['paper_experiment_hz'])} | "
                     f"{r['simulated_vs_experiment_pct']:+.2f} % |")
    return "\n".join(lines)


def figure4(duration_s: float = 1.0, speed_rpm: float = 4000.0, seed: int = 0,
            sizes_mm: tuple = FIGURE4_SIZES_MM, **simulate_kwargs: Any) -> list:
    """The records of figure 4: ``acc_y4`` at ``speed_rpm`` for each defect size."""
    return [simulate(speed_rpm=speed_rpm, defect_mm=d, duration_s=duration_s, seed=seed,
                     channels=["acc_y4"], **simulate_kwargs) for d in sizes_mm]


def figure4_rows(sims: list) -> list[dict]:
    """Per record: RMS, peak, kurtosis, the envelope line at fb (amplitude, and over its
    floor) and the line's frequency."""
    rows = []
    for sim in sims:
        x = sim["acc_y4"].astype(np.float64)
        st = time_statistics(x)
        fe, ae = envelope_spectrum(x, sim.sample_rate_hz, ENVELOPE_BAND_HZ)
        fb = sim.frequencies["fb"]
        rows.append({"defect_mm": sim.params["defect_mm"], "rms": float(st["rms"]),
                     "peak": float(np.abs(x).max()), "kurtosis": float(st["kurtosis"]),
                     "env_fb": float(peak_near(fe, ae, fb, 1)[1]),
                     "fb_prominence": float(line_prominence(fe, ae, fb)),
                     "fb_found_hz": refined_peak(fe, ae, fb)[0], "fb_theory_hz": fb})
    return rows


def figure4_markdown(rows: list[dict]) -> str:
    lines = ["| defect (mm) | RMS (m/s^2) | peak (m/s^2) | kurtosis | envelope at fb (m/s^2) | "
             "fb line over floor | fb found / theory (Hz) |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['defect_mm']:g} | {r['rms']:.3f} | {r['peak']:.2f} | "
                     f"{r['kurtosis']:.1f} | {r['env_fb']:.3f} | {r['fb_prominence']:.0f}x | "
                     f"{r['fb_found_hz']:.1f} / {r['fb_theory_hz']:.1f} |")
    return "\n".join(lines)


def plot_figure4(sims: list, path: str, window_s: float = 0.1) -> None:
    """Three rows (defect sizes): the acceleration over ``window_s``, its amplitude spectrum
    to 6 kHz, and its envelope spectrum to 1.5 kHz with fc, fb and fb +- fc marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(sims), 3, figsize=(12, 2.4 * len(sims) + 0.5), squeeze=False)
    for row, sim in zip(axes, sims):
        x = sim["acc_y4"].astype(np.float64)
        rate = sim.sample_rate_hz
        n = int(window_s * rate)
        f = sim.frequencies
        row[0].plot(np.arange(n) / rate * 1e3, x[:n], lw=0.6, color="k")
        row[0].set_ylabel(f"{sim.params['defect_mm']:g} mm\nacc_y4 (m/s^2)")
        fa, aa = amplitude_spectrum(x, rate)
        sel = fa <= 6000
        row[1].plot(fa[sel], aa[sel], lw=0.6, color="k")
        fe, ae = envelope_spectrum(x, rate, ENVELOPE_BAND_HZ)
        sel = fe <= 1500
        row[2].plot(fe[sel], ae[sel], lw=0.7, color="k")
        for name, val, col in (("fc", f["fc"], "tab:blue"), ("fb", f["fb"], "tab:red"),
                               ("fb-fc", f["fb"] - f["fc"], "tab:orange"),
                               ("fb+fc", f["fb"] + f["fc"], "tab:orange")):
            row[2].axvline(val, color=col, lw=0.8, ls="--", alpha=0.7, label=name)
    axes[0, 0].set_title(f"time response, {sims[0].params['speed_rpm']:g} rpm")
    axes[0, 1].set_title("amplitude spectrum")
    axes[0, 2].set_title("envelope spectrum (2-10 kHz band)")
    axes[0, 2].legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("time (ms)")
    axes[-1, 1].set_xlabel("frequency (Hz)")
    axes[-1, 2].set_xlabel("frequency (Hz)")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=130, format="png")
    plt.close(fig)


def write_paper(out_dir: str, duration_s: float = 1.0, table_duration_s: float = 4.0,
                seed: int = 0) -> dict:
    """Write figure 4 (PNG and its table) and table 2 (Markdown and CSV) under ``out_dir``."""
    import csv
    import io

    if not out_dir:
        raise UserError("out_dir must be a directory path, got an empty value; e.g. "
                        "--out docs/paper")
    for key, v in (("duration_s", duration_s), ("table_duration_s", table_duration_s)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0.25):
            raise UserError(f"{key} must be a time >= 0.25 s, got {v!r}; the spectra need "
                            "several cage revolutions (fc is about 29 Hz at 4000 rpm)")
    os.makedirs(out_dir, exist_ok=True)
    sims = figure4(duration_s=duration_s, seed=seed)
    fig_rows = figure4_rows(sims)
    rows = table2(duration_s=table_duration_s, seed=seed)
    paths = {name: os.path.join(out_dir, name) for name in
             ("figure4.png", "figure4.md", "table2.md", "table2.csv")}
    plot_figure4(sims, paths["figure4.png"])
    fig_md = figure4_markdown(fig_rows)
    tab_md = table2_markdown(rows)
    write_text_atomic(paths["figure4.md"], fig_md + "\n")
    write_text_atomic(paths["table2.md"], tab_md + "\n")
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]))
    w.writeheader()
    w.writerows(rows)
    write_text_atomic(paths["table2.csv"], buf.getvalue())
    return {"paths": paths, "figure4": fig_rows, "table2": rows, "figure4_md": fig_md,
            "table2_md": tab_md}

