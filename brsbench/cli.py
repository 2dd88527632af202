"""Console entry points (``[project.scripts]`` in pyproject.toml)."""

from __future__ import annotations

import sys

import numpy as np

from brsbench.config import register_configs


def summarize(sim, band_hz=(2000.0, 10000.0)) -> str:
    """A plain-text summary of a record: statistics per channel and the envelope lines."""
    from scipy.stats import kurtosis

    from brsbench.generator.spectra import envelope_spectrum, line_prominence, peak_near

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
        cells = []
        if name.startswith("acc"):
            fe, env = envelope_spectrum(x, sim.sample_rate_hz, band_hz)
            for key in ("fc", "fb"):
                fp, _ = peak_near(fe, env, f[key], 1)
                cells.append(f"{key} {fp:.1f} (x{line_prominence(fe, env, f[key]):.0f})")
        lines.append(f"{name:<9} {x.std():11.4g} {np.abs(x).max():11.4g} "
                     f"{kurtosis(x, fisher=False):9.2f}   " + ", ".join(cells))
    return "\n".join(lines)


def simulate_main(argv=None) -> None:
    """``brsbench-simulate``: one case, summarised; ``out=PATH.npz`` saves it too."""
    import hydra
    from omegaconf import OmegaConf

    register_configs()

    @hydra.main(config_path="pkg://brsbench.conf", config_name="simulate", version_base="1.3")
    def _app(cfg) -> None:
        from brsbench.generator import simulate

        conf = OmegaConf.to_container(cfg, resolve=True)
        out = conf.pop("out")
        try:
            sim = simulate(conf)
        except ValueError as err:  # bad input: one clear line, not a traceback
            print(f"error: {err}", file=sys.stderr)
            raise SystemExit(2) from None
        print(summarize(sim))
        if out:
            np.savez_compressed(out, signals=sim.signals, channels=np.array(sim.channels),
                                sample_rate_hz=sim.sample_rate_hz,
                                config=OmegaConf.to_yaml(cfg))
            print(f"\nwrote {out}")

    if argv is not None:
        sys.argv = [sys.argv[0], *argv]
    _app()
