"""Bifurcation diagrams (the paper's figure 3): Poincare sections over a grid of speeds.

Three phases per speed, all speeds in parallel over the cores (``_kernels.sample_batch``, one
speed per chunk, the most expensive first so that the threads finish together):

1. settle from the static equilibrium, keeping the whole state at the end;
2. from there, sample the displacements ``points_per_revolution`` times per revolution for
   ``revolutions`` revolutions: the samples at shaft angle 0 (where the unbalance force points
   along +x) are the Poincare section of the stroboscopic map, all of them give the orbit's
   size, the scale of the period test. They are the integrator's own dense output at those
   instants, with no decimation filter between them;
3. from the same settled state, the largest Lyapunov exponent (Benettin): the state and a
   companion ``lyapunov_d0_m`` away advance one revolution at a time, the companion pulled
   back after each.

``write_bifurcation`` (the ``brsbench-bifurcation`` app) writes the sections, the motion
class per speed (``classify``), the ranges and the diagram.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from brsbench.config import BifurcationConfig, SimulateConfig, SpeedGridConfig, load
from brsbench.errors import SimulationError, invalid
from brsbench.files import atomic_path, write_text_atomic
from brsbench.generator.simulate import (STATE_CHANNELS, integrator_settings, parse_channels,
                                         prepare, sample_from)

from .motion import Motion, classify_motion, largest_lyapunov


@dataclass
class Sections:
    """The sections of a speed sweep.

    ``section``: shape ``(n_speeds, n_channels, revolutions)``, m; ``orbit_ptp``: each channel's
    peak-to-peak over the whole sampled orbit, ``(n_speeds, n_channels)``, m; ``steps``: the
    integrator's accepted steps per speed over the section; ``lyapunov``: the largest Lyapunov
    exponent per revolution (NaN when not measured).
    """

    speeds_rpm: np.ndarray
    channels: tuple
    section: np.ndarray
    orbit_ptp: np.ndarray
    steps: np.ndarray
    lyapunov: np.ndarray
    config: dict = field(default_factory=dict, repr=False)


def speed_grid(start_rpm: float, stop_rpm: float, n: int) -> np.ndarray:
    """``n`` speeds evenly from ``start_rpm`` to ``stop_rpm``, both included (rpm)."""
    g = load(SpeedGridConfig, {"start_rpm": start_rpm, "stop_rpm": stop_rpm, "n": n})
    if g.stop_rpm < g.start_rpm or (g.n > 1 and g.stop_rpm == g.start_rpm):
        raise invalid("speeds.stop_rpm", g.stop_rpm, f"> speeds.start_rpm ({g.start_rpm:g})",
                      "swap them, or pass speeds.n=1 for a single speed")
    return np.linspace(g.start_rpm, g.stop_rpm, g.n)


#: The Lyapunov distance weighs a velocity as a displacement times 2 pi 500 Hz (the first modes).
_WEIGHTS = np.r_[np.ones(10), np.full(10, 1.0 / (2.0 * np.pi * 500.0))]


def poincare_sections(cfg: BifurcationConfig | dict | None = None, **overrides: Any) -> Sections:
    """Simulate every speed of ``cfg.speeds`` and sample its Poincare section.

    ``cfg`` (a :class:`brsbench.config.BifurcationConfig` or a mapping of its keys, updated by
    ``overrides``): the speeds, ``revolutions`` sampled after settling for at least
    ``settle_s`` seconds and ``settle_revolutions`` revolutions (whichever is longer, rounded
    up to whole revolutions), the channels (displacements ``disp_<x|y><node>``), the defect,
    clearance and seed of the case, and the rotor and integrator. From the settled state, the
    largest Lyapunov exponent is measured over ``lyapunov_revolutions`` revolutions (Benettin:
    a companion ``lyapunov_d0_m`` away, pulled back after every revolution).
    """
    c = load(BifurcationConfig, cfg, overrides)
    speeds = speed_grid(c.speeds.start_rpm, c.speeds.stop_rpm, c.speeds.n)
    revs, m = c.revolutions, c.points_per_revolution
    if revs < 2 * c.max_period:
        raise invalid("revolutions", revs, f">= 2 x max_period = {2 * c.max_period}",
                      "the section needs two repeats of the longest period sought; e.g. "
                      "revolutions=200")
    settle_revs, n_lyap, d0 = c.settle_revolutions, c.lyapunov_revolutions, c.lyapunov_d0_m
    if c.rotor.flexible_housings:
        raise invalid("rotor.flexible_housings", True, "false for a bifurcation diagram",
                      "the diagram is the paper's figure 3, of the rigid-housing model; its "
                      "sections and Lyapunov exponents are measured on the 20-state system")
    names, codes = parse_channels(c.channels, flexible=False)
    for i, name in enumerate(names):
        if not name.startswith("disp_"):
            raise invalid(f"channels[{i}]", name, "a displacement channel disp_<x|y><node>",
                          "the section samples displacements, e.g. channels=[disp_x4,disp_y4]")
    preps = []
    for k, rpm in enumerate(speeds):
        sc = load(SimulateConfig, {"speed_rpm": float(rpm), "defect_mm": c.defect_mm,
                                    "clearance_um": c.clearance_um, "seed": c.seed,
                                    "channels": list(names), "rotor": c.rotor,
                                    "integrator": c.integrator})
        preps.append(prepare(sc, where=f"speeds[{k}] "))
    n = len(speeds)
    period = 60.0 / speeds
    t_settle = np.maximum(settle_revs, np.ceil(c.settle_s / period - 1e-9)) * period
    params = np.stack([p.params for p in preps])
    runner = _Runner(params, speeds, c)
    with runner:
        # settle (longest first, so that the threads finish together), then the section
        y_settled, _ = runner.run(np.stack([p.y0 for p in preps]), np.zeros(n), t_settle,
                                  period, STATE_CHANNELS, 1,
                                  np.argsort(-t_settle, kind="stable"), c.batch_size, "settling")
        y_settled = y_settled[..., 0]
        out, steps = runner.run(y_settled, t_settle, t_settle, period / m, codes, revs * m,
                                np.argsort(-period, kind="stable"), c.batch_size, "sections")
        lyap = (np.full(n, np.nan) if n_lyap == 0 else
                _lyapunov(runner, y_settled, t_settle, period, n_lyap, d0))
    orbit = out.reshape(n, len(names), revs, m)
    return Sections(speeds_rpm=speeds, channels=names,
                    section=np.ascontiguousarray(orbit[..., 0]),
                    orbit_ptp=np.ptp(out, axis=2), steps=steps, lyapunov=lyap,
                    config=dataclasses.asdict(c))


def _lyapunov(runner: "_Runner", y: np.ndarray, t0: np.ndarray, period: np.ndarray,
              n_revs: int, d0: float) -> np.ndarray:
    """Largest Lyapunov exponent per revolution at every speed, both trajectories of every
    speed in one parallel batch per revolution."""
    n = y.shape[0]
    period2 = np.concatenate([period, period])
    order = np.argsort(-period2, kind="stable")

    def advance(ya, yb, i):
        start = np.concatenate([t0, t0]) + i * period2
        states, _ = runner.run(np.concatenate([ya, yb]), start, start + period2, period2,
                               STATE_CHANNELS, 1, order, 2 * n, None, pairs=True)
        return states[:n, :, 0], states[n:, :, 0]

    runner.bar.reset(total=n_revs)
    runner.bar.set_description("lyapunov")
    lam = largest_lyapunov(advance, y, d0, n_revs, tau=1.0, weights=_WEIGHTS)
    return lam


class _Runner:
    """Runs ``_kernels.sample_batch`` over chosen cases in batches, with one progress bar and
    the thread count and chunk size set for the duration."""

    def __init__(self, params: np.ndarray, speeds_rpm: np.ndarray, c: BifurcationConfig):
        self.params, self.speeds_rpm, self.c = params, speeds_rpm, c
        # rk4 steps: those of a dataset's record (25.6 kHz x 4 x substeps), whatever the
        # recording interval of a run; dopri5 chooses its own
        d = SimulateConfig()
        self.rk4_h = (1.0 / (d.sample_rate_hz * d.oversample * c.integrator.substeps)
                      if c.integrator.method == "rk4" else None)

    def __enter__(self):
        import numba
        from tqdm.auto import tqdm

        self._old = numba.get_num_threads()
        if self.c.n_threads is not None:
            numba.set_num_threads(min(int(self.c.n_threads), numba.config.NUMBA_NUM_THREADS))
        self.bar = tqdm(total=0, unit="speed", disable=not self.c.progress)
        return self

    def __exit__(self, *exc):
        import numba

        self.bar.close()
        numba.set_num_threads(self._old)

    def run(self, y0, t0, t_first, dt_out, codes, n_out, order, batch, what, pairs=False):
        """Cases ``order`` from ``y0`` at ``t0``, recorded at ``t_first + i dt_out``; with
        ``pairs`` the cases are every speed twice (a trajectory and its companion)."""
        reps = 2 if pairs else 1
        params = np.tile(self.params, (reps, 1))
        it = self.c.integrator
        if self.rk4_h is not None:  # rk4 takes `substeps` steps per recording interval
            sub = np.maximum(1.0, np.ceil(np.asarray(dt_out) / self.rk4_h - 1e-9))
            settings = np.stack([integrator_settings(it, substeps=int(k)) for k in sub])
        else:
            settings = np.tile(integrator_settings(it), (len(params), 1))
        rpm = np.tile(self.speeds_rpm, reps)
        n = len(order)
        out = np.empty((n, codes.shape[0], n_out))
        steps = np.zeros(n, dtype=np.int64)
        if what:
            self.bar.reset(total=n)
            self.bar.set_description(what)
        for lo in range(0, n, batch):
            idx = order[lo:lo + batch]
            buf, counts, failures = sample_from(params[idx], y0[idx], t0[idx], t_first[idx],
                                                dt_out[idx], codes, settings[idx], n_out)
            for j, why in failures.items():
                i = idx[j]
                raise SimulationError(
                    f"speed {rpm[i]:g} rpm ({what or 'lyapunov'}, from t = {t0[i]:.6g} s): "
                    f"{why}; try a smaller integrator.rtol, or check the rotor parameters")
            out[idx] = buf
            steps[idx] = counts
            self.bar.update(len(idx) if what else 0)
        if not what:
            self.bar.update(1)
        return out, steps


def classify(s: Sections, max_period: int = 8, rtol: float = 1e-3, atol_m: float = 1e-11,
             chaos_lyapunov: float = 0.01, chaos_k: float = 0.5) -> list[Motion]:
    """The motion at each speed (:func:`brsbench.analysis.motion.classify_motion`): period-n
    when every channel's section repeats within ``atol_m + rtol * orbit peak-to-peak``; else
    chaotic when the largest Lyapunov exponent exceeds ``chaos_lyapunov`` per revolution (by
    the 0-1 test's K > ``chaos_k`` where it was not measured)."""
    out = []
    for k in range(len(s.speeds_rpm)):
        lam = s.lyapunov[k]
        out.append(classify_motion(s.section[k], max_period=max_period, rtol=rtol, atol=atol_m,
                                   scale=s.orbit_ptp[k],
                                   lyapunov=None if np.isnan(lam) else float(lam),
                                   chaos_lyapunov=chaos_lyapunov, chaos_k=chaos_k))
    return out


def motion_ranges(speeds_rpm: Sequence[float], labels: Sequence[str]) -> list[tuple]:
    """Runs of equal labels over the (sorted) speeds: ``[(first_rpm, last_rpm, label), ...]``."""
    runs: list[tuple] = []
    for rpm, lab in zip(speeds_rpm, labels):
        if runs and runs[-1][2] == lab:
            runs[-1] = (runs[-1][0], float(rpm), lab)
        else:
            runs.append((float(rpm), float(rpm), lab))
    return runs


# --------------------------------------------------------------------------- outputs

_COLOURS = {"period-1": "tab:green", "period-n": "tab:blue", "quasi-periodic": "tab:orange",
            "chaotic": "tab:red"}


def motion_table(s: Sections, motions: Sequence[Motion]):
    """One row per speed: the class, its label (``period-3``), K and the section's spread."""
    import pyarrow as pa

    cols: dict[str, Any] = {
        "speed_rpm": s.speeds_rpm,
        "motion": [m.kind for m in motions],
        "label": [m.label for m in motions],
        "period": pa.array([m.period for m in motions], type=pa.int32()),
        "k01": pa.array([m.k for m in motions], type=pa.float64()),
        "lyapunov_per_rev": s.lyapunov,
        "steps": s.steps,
    }
    for j, ch in enumerate(s.channels):
        cols[f"section_ptp_{ch}_m"] = np.ptp(s.section[:, j], axis=1)
        cols[f"orbit_ptp_{ch}_m"] = s.orbit_ptp[:, j]
    return pa.table(cols)


def section_table(s: Sections):
    """The section points in long form: speed_rpm, revolution, one column per channel (m)."""
    import pyarrow as pa

    n, _, revs = s.section.shape
    cols: dict[str, Any] = {"speed_rpm": np.repeat(s.speeds_rpm, revs),
                            "revolution": np.tile(np.arange(revs, dtype=np.int32), n)}
    for j, ch in enumerate(s.channels):
        cols[ch] = s.section[:, j].ravel()
    return pa.table(cols)


def plot_diagram(s: Sections, motions: Sequence[Motion], path: str) -> None:
    """The bifurcation diagram: speed against the section points, one panel per channel, with
    the motion class of each speed as a coloured strip under the points."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    nch = len(s.channels)
    fig, axes = plt.subplots(nch, 1, figsize=(9, 2.8 * nch + 0.6), sharex=True, squeeze=False)
    revs = s.section.shape[2]
    step = float(np.median(np.diff(s.speeds_rpm))) if len(s.speeds_rpm) > 1 else 1000.0
    for j, ax in enumerate(axes[:, 0]):
        y = s.section[:, j] * 1e6
        ax.scatter(np.repeat(s.speeds_rpm, revs), y.ravel(), s=2.0, c="k", marker=".",
                   linewidths=0, rasterized=True)
        lo, hi = float(y.min()), float(y.max())
        pad = 0.08 * (hi - lo or 1.0)
        for rpm, m in zip(s.speeds_rpm, motions):
            ax.add_patch(matplotlib.patches.Rectangle((rpm - step / 2, lo - 2 * pad), step, pad,
                                                      color=_COLOURS[m.kind], lw=0))
        ax.set_ylim(lo - 2.2 * pad, hi + pad)
        ax.set_ylabel(f"{s.channels[j]} (um)")
    handles = [matplotlib.patches.Patch(color=v, label=k) for k, v in _COLOURS.items()]
    axes[0, 0].legend(handles=handles, loc="upper right", fontsize=7, ncol=4)
    axes[-1, 0].set_xlabel("shaft speed (rpm)")
    cfg = s.config
    axes[0, 0].set_title(f"Poincare sections, {revs} revolutions per speed; defect "
                         f"{cfg.get('defect_mm', float('nan')):g} mm, clearance "
                         f"{cfg.get('clearance_um', float('nan')):g} um", fontsize=9)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=150, format="png")
    plt.close(fig)


def ranges_markdown(s: Sections, motions: Sequence[Motion]) -> str:
    """The contiguous speed ranges of each motion label, as a Markdown table."""
    lines = ["| speeds (rpm) | motion |", "|---|---|"]
    for a, b, lab in motion_ranges(s.speeds_rpm, [m.label for m in motions]):
        lines.append(f"| {a:,.0f}-{b:,.0f} | {lab} |" if a != b else f"| {a:,.0f} | {lab} |")
    return "\n".join(lines)


def write_bifurcation(cfg: BifurcationConfig | dict | None = None, **overrides: Any) -> dict:
    """Run the sweep and write under ``out_dir``: ``sections.parquet``, ``motion.csv``,
    ``motion.md``, ``bifurcation.png`` and ``config.yaml``. Returns their paths and the
    ranges table. Each file is written whole or not at all."""
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq
    import yaml

    c = load(BifurcationConfig, cfg, overrides)
    if not c.out_dir or c.out_dir == "???":
        raise invalid("out_dir", c.out_dir, "a directory path", "e.g. out_dir=results/bifurcation")
    s = poincare_sections(c)
    motions = classify(s, max_period=c.max_period, rtol=c.period_rtol, atol_m=c.period_atol_m,
                       chaos_lyapunov=c.chaos_lyapunov, chaos_k=c.chaos_k)
    os.makedirs(c.out_dir, exist_ok=True)
    paths = {k: os.path.join(c.out_dir, v) for k, v in (
        ("sections", "sections.parquet"), ("motion", "motion.csv"), ("ranges", "motion.md"),
        ("diagram", "bifurcation.png"), ("config", "config.yaml"))}
    md = ranges_markdown(s, motions)
    with atomic_path(paths["sections"]) as tmp:
        pq.write_table(section_table(s), tmp)
    with atomic_path(paths["motion"]) as tmp:
        pacsv.write_csv(motion_table(s, motions), tmp)
    write_text_atomic(paths["ranges"], md + "\n")
    write_text_atomic(paths["config"], yaml.safe_dump(s.config, sort_keys=False))
    plot_diagram(s, motions, paths["diagram"])
    return {"paths": paths, "ranges": md, "sections": s, "motions": motions}
