"""``brsbench-simulate``: one case, summarised against the bearing's frequencies;
``out=PATH.npz`` saves it too."""

from __future__ import annotations

import numpy as np
from omegaconf import OmegaConf

from brsbench.analysis.spectra import (ENVELOPE_BAND_HZ, envelope_spectrum, line_prominence,
                                       peak_near, time_statistics)
from brsbench.files import atomic_path
from brsbench.generator import Simulation, simulate

from . import hydra_command


def summary_text(sim: Simulation, band_hz: tuple = ENVELOPE_BAND_HZ) -> str:
    """A plain-text summary of a record: statistics per channel and the envelope lines."""
    p, f = sim.params, sim.frequencies
    lines = [
        f"case: speed {p['speed_rpm']:g} rpm, defect {p['defect_mm']:g} mm, clearance "
        f"{p['clearance_um']:g} um, snr {p['snr_db']:g} dB, seed {p['seed']}",
        f"record: {sim.signals.shape[1]} samples at {sim.sample_rate_hz:g} Hz, "
        f"{sim.stats['steps']} integrator steps ({sim.stats['rejected']} rejected)",
        "defective bearing, theory (Hz): " + ", ".join(f"{k} {v:.2f}" for k, v in f.items()),
        "",
        f"{'channel':<9} {'rms':>11} {'peak':>11} {'kurtosis':>9}   envelope lines "
        f"({band_hz[0]:g}-{band_hz[1]:g} Hz band): found Hz (x floor)",
    ]
    for name, x in zip(sim.channels, sim.signals):
        x = x.astype(np.float64)
        st = time_statistics(x)
        cells = []
        if name.startswith("acc"):
            fe, env = envelope_spectrum(x, sim.sample_rate_hz, band_hz)
            for key in ("fc", "fb"):
                fp, _ = peak_near(fe, env, f[key], 1)
                cells.append(f"{key} {fp:.1f} (x{line_prominence(fe, env, f[key]):.0f})")
        lines.append(f"{name:<9} {x.std():11.4g} {np.abs(x).max():11.4g} "
                     f"{float(st['kurtosis']):9.2f}   " + ", ".join(cells))
    return "\n".join(lines)


def run(cfg) -> None:
    """``brsbench-simulate``: one case, summarised; ``out=PATH.npz`` saves it too."""
    conf = OmegaConf.to_container(cfg, resolve=True)
    out = conf.pop("out")
    sim = simulate(conf)
    print(summary_text(sim))
    if out:
        with atomic_path(out) as tmp, open(tmp, "wb") as f:
            np.savez_compressed(f, signals=sim.signals, channels=np.array(sim.channels),
                                sample_rate_hz=sim.sample_rate_hz,
                                config=OmegaConf.to_yaml(cfg))
        print(f"\nwrote {out}")


main = hydra_command("simulate", run)
