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


def _overrides_command(name: str, shard_count: int | None = None) -> str:
    """The command line that makes this output. A job of a multirun over shards stands for the
    whole multirun: its own ``shard.index=N`` becomes ``-m 'shard.index=range(0,count)'``."""
    import shlex

    from hydra.core.hydra_config import HydraConfig

    task = list(HydraConfig.get().overrides.task)
    per_shard = any(o.startswith("shard.index=") for o in task)
    task = [o for o in task if not o.startswith("shard.index=")]
    if per_shard and shard_count is not None:
        return " ".join([name, "-m", *(shlex.quote(o) for o in task),
                         shlex.quote(f"shard.index=range(0,{shard_count})")])
    return " ".join([name, *(shlex.quote(o) for o in task)])


def generate_main(argv=None) -> None:
    """``brsbench-generate``: write a dataset, or one shard of it (``shard.index=``)."""
    import hydra
    from omegaconf import OmegaConf

    register_configs()

    @hydra.main(config_path="pkg://brsbench.conf", config_name="generate", version_base="1.3")
    def _app(cfg) -> None:
        from brsbench.datasets import write_dataset

        try:
            report = write_dataset(OmegaConf.to_container(cfg, resolve=True),
                                   command=_overrides_command("brsbench-generate",
                                                              cfg.shard.count))
        except ValueError as err:  # bad input: one clear line, not a traceback
            print(f"error: {err}", file=sys.stderr)
            raise SystemExit(2) from None
        done = "complete: manifest.json and README.md written" if report.complete else \
            "waiting for the other shards"
        print(f"{report.out_dir}: shards written {report.written}, verified and skipped "
              f"{report.skipped}; {report.rows} rows in {report.seconds:.1f} s "
              f"({report.simulate_seconds:.1f} s simulating); {done}")
        if report.summary:
            print(report.summary)

    if argv is not None:
        sys.argv = [sys.argv[0], *argv]
    _app()


def bench_main(argv=None) -> None:
    """``brsbench-bench``: train and evaluate one (model, task, split, seed); -m sweeps them."""
    import hydra
    from hydra.utils import instantiate
    from omegaconf import OmegaConf

    register_configs()

    @hydra.main(config_path="pkg://brsbench.conf", config_name="bench", version_base="1.3")
    def _app(cfg) -> None:
        from brsbench.models.benchmark import load, result_path, run
        from brsbench.models.training import TorchClassifier

        conf = OmegaConf.to_container(cfg, resolve=True)
        try:
            _, _, meta, _ = load(cfg.data_dir)  # opened once: run() reads the same cache
            estimator = instantiate(cfg.model.estimator, seed=cfg.seed,
                                    sample_rate_hz=meta["config"]["sample_rate_hz"])
            split = dict(conf["split"])
            name = split.pop("name")
            if isinstance(estimator, TorchClassifier):
                estimator.checkpoint_path = result_path(
                    cfg.results_dir, cfg.task.name, name, cfg.model.name, cfg.seed)[:-5] + ".pt"
                estimator.progress = True
            rec = run(cfg.model.name, estimator, data_dir=cfg.data_dir,
                      results_dir=cfg.results_dir, task=cfg.task.name, split=name,
                      seed=cfg.seed, split_kwargs=split, config=conf)
        except (ValueError, FileNotFoundError) as err:
            print(f"error: {err}", file=sys.stderr)
            raise SystemExit(2) from None
        m = rec["metrics"]
        print(f"{rec['model']:>14} {rec['task']:>6} {rec['split']:>15} seed {rec['seed']}: "
              f"accuracy {m['accuracy']:.3f}, macro-F1 {m['macro_f1']:.3f}"
              + (f", AUROC {m['auroc']:.3f}" if "auroc" in m else f", MAE {m['mae_mm']:.3f} mm")
              + f" ({rec['train_seconds']:.1f} s training)")

    if argv is not None:
        sys.argv = [sys.argv[0], *argv]
    _app()


def bifurcation_main(argv=None) -> None:
    """``brsbench-bifurcation out_dir=DIR``: Poincare sections over speeds, motion classes and
    the diagram (the paper's figure 3)."""
    import hydra
    from omegaconf import OmegaConf

    register_configs()

    @hydra.main(config_path="pkg://brsbench.conf", config_name="bifurcation",
                version_base="1.3")
    def _app(cfg) -> None:
        import time

        from brsbench.generator.bifurcation import write_bifurcation
        from brsbench.generator.simulate import SimulationError

        t = time.perf_counter()
        try:
            res = write_bifurcation(OmegaConf.to_container(cfg, resolve=True))
        except (ValueError, SimulationError) as err:
            print(f"error: {err}", file=sys.stderr)
            raise SystemExit(2) from None
        s = res["sections"]
        print(f"{len(s.speeds_rpm)} speeds x {s.section.shape[2]} revolutions in "
              f"{time.perf_counter() - t:.1f} s\n")
        print(res["ranges"])
        print("\nwrote " + ", ".join(res["paths"].values()))

    if argv is not None:
        sys.argv = [sys.argv[0], *argv]
    _app()


def leaderboard_main(argv=None) -> None:
    """``brsbench-leaderboard RESULTS_DIR``: print the leaderboard and write its files."""
    import argparse

    from brsbench.models.leaderboard import build

    ap = argparse.ArgumentParser(prog="brsbench-leaderboard",
                                 description="Aggregate brsbench-bench results over seeds.")
    ap.add_argument("results_dir")
    ap.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    args = ap.parse_args(argv)
    try:
        md, _, written = build(args.results_dir, plots=not args.no_plots)
    except (ValueError, FileNotFoundError) as err:
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    print(md)
    print(f"wrote {args.results_dir}/leaderboard.md, leaderboard.csv"
          + (f" and {len(written)} plots" if written else ""))


def stats_main(argv=None) -> None:
    """``brsbench-stats summarize DATASET`` and ``brsbench-stats compare BASELINE DATASET``."""
    import argparse
    import json

    from brsbench.datasets.stats import (compare, drift_table, load_summary, summarize,
                                         write_summary)

    ap = argparse.ArgumentParser(prog="brsbench-stats",
                                 description="Signal statistics of a dataset per condition, "
                                             "and a regression check against a baseline.")
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("summarize", help="statistics per condition group, as JSON")
    s.add_argument("dataset", help="a dataset directory (local path or URI)")
    s.add_argument("--out", help="write the JSON here (default: print it)")
    c = sub.add_parser("compare", help="what drifted beyond the tolerances; exit 1 if any")
    c.add_argument("baseline", help="a summary JSON file, or a dataset directory")
    c.add_argument("dataset", help="a dataset directory, or a summary JSON file")
    args = ap.parse_args(argv)

    def _summary(path):
        return load_summary(path) if path.endswith(".json") else summarize(path)

    try:
        if args.cmd == "summarize":
            summary = summarize(args.dataset)
            if args.out:
                write_summary(summary, args.out)
                print(f"{args.dataset}: {len(summary['groups'])} groups, "
                      f"{summary['dataset']['rows']} windows; wrote {args.out}")
            else:
                print(json.dumps(summary, indent=1))
            return
        drift = compare(_summary(args.baseline), _summary(args.dataset))
    except (ValueError, FileNotFoundError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    print(drift_table(drift))
    if drift:
        print(f"\n{len(drift)} statistics drifted from {args.baseline}", file=sys.stderr)
        raise SystemExit(1)


def paper_main(argv=None) -> None:
    """``brsbench-paper --out DIR``: the paper's figure 4 and table 2 from this simulator."""
    import argparse

    from brsbench.generator.paper import write_paper

    ap = argparse.ArgumentParser(prog="brsbench-paper",
                                 description="The source paper's figure 4 (responses for "
                                             "0.15/0.3/0.6 mm at 4000 rpm) and table 2 "
                                             "(frequencies at 6000 rpm), side by side with "
                                             "the paper's numbers.")
    ap.add_argument("--out", default="results/paper", help="output folder (results/paper)")
    ap.add_argument("--duration", type=float, default=1.0,
                    help="record length of figure 4, s (1.0)")
    ap.add_argument("--table-duration", type=float, default=4.0,
                    help="record length of table 2, s (4.0: 0.25 Hz bins)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    try:
        res = write_paper(args.out, duration_s=args.duration,
                          table_duration_s=args.table_duration, seed=args.seed)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    print("Figure 4 (4000 rpm, acc_y4):\n" + res["figure4_md"])
    print("\nTable 2 (6000 rpm):\n" + res["table2_md"])
    print("\nwrote " + ", ".join(res["paths"].values()))
