"""Simulator speed, printed in one run (figures for the README).

0. The kernel against the previous one (``--base``, default 1ea5dcb, the kernel before issue
   21's speed-ups): that commit's generator package is materialised under build/bench_prev/
   (kept, so numba's cache survives between runs) and imported under another name beside this
   one; both run the default and the housing case interleaved, one thread, median of
   ``--repeats`` runs, with the ratio and the largest change of any output as a share of its
   channel's peak (issue 21 allows 1e-6: round-off). Also the accepted and rejected steps and
   the RHS evaluations per integrated second (stages: 1 + 6 per attempted step; recording: one
   per oversampled sample, each evaluating only what the recorded channels need since issue 21).
1. Simulated seconds per CPU-second on one thread at the default case (4000 rpm, 0.3 mm defect,
   1 um clearance, 25,600 Hz, channels acc_x4 and acc_y4, default dopri5 tolerances), counting
   the recorded second only and counting everything integrated (settling included).
   Beside it, the same case with the options of docs/model.md sections 10-12 on: flexible
   housings (3 kHz), a two-mode sensor path on the rear housing, the edge-impact defect and
   the spin axis's wander (the housing case), in the same run.
2. The speed-up of a batch on two threads over one.
3. The ratio against the scipy oracle (tests/oracle.py: the same equations in numpy, solved by
   solve_ivp's RK45, the same Dormand-Prince pair, at the same tolerances, restarted at each
   defect-window edge), timed on a short run and scaled per simulated second.

Every figure is a median of several runs; speed is reported as ratios where it is compared, as
this machine's absolute timings drift. Usage: python scripts/bench_simulator.py [--repeats N]
"""

import argparse
import importlib
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from brsbench.generator import simulate, simulate_batch  # noqa: E402
from brsbench.config import IntegratorConfig, SimulateConfig  # noqa: E402
from oracle import Oracle  # noqa: E402

DEFAULT = dict(speed_rpm=4000.0, defect_mm=0.3, clearance_um=1.0, sample_rate_hz=25600.0,
               channels=["acc_x4", "acc_y4"])
HOUSED = dict(DEFAULT, channels=["acc_x4", "acc_y4", "acc_yh4"],
              rotor=dict(flexible_housings=True),
              sensor=dict(channel="acc_yh4", freq_hz=[2800.0, 3300.0], zeta=[0.03, 0.03],
                          gain=[0.5, 0.5]),
              defect_model=dict(profile="edge", contact_share=0.6))
# the rough ball defect (docs/model.md section 14) with the housings and the sensor path, and
# a rough outer-race defect likewise: cases the previous kernel cannot run, timed beside it
ROUGH = dict(HOUSED, defect_model=dict(profile="rough", contact_share=0.6))
OUTER = dict(HOUSED, defect_location="outer", defect_model=dict(profile="rough"))
# and with balls of unequal sizes (section 17), which puts the test bearing on the general loop
SIZED = dict(OUTER, rotor=dict(flexible_housings=True, ball_size_um=0.3))


def _median_time(fn, repeats, clock=time.perf_counter):
    out = []
    for _ in range(repeats):
        t0 = clock()
        fn()
        out.append(clock() - t0)
    return statistics.median(out)


ROOT = Path(__file__).resolve().parents[1]


def previous_generator(rev: str):
    """The generator package of commit ``rev``, imported as ``prevgen_<rev>`` (files rewritten
    only when they differ, so numba's on-disk cache stays valid)."""
    files = subprocess.run(["git", "ls-tree", "--name-only", f"{rev}:generator"], cwd=ROOT,
                           check=True, capture_output=True, text=True).stdout.split()
    name = f"prevgen_{rev}"
    pkg = ROOT / "build" / "bench_prev" / name
    pkg.mkdir(parents=True, exist_ok=True)
    for f in files:
        if not f.endswith(".py"):
            continue
        text = subprocess.run(["git", "show", f"{rev}:generator/{f}"], cwd=ROOT, check=True,
                              capture_output=True, text=True).stdout
        if f == "__init__.py":  # its guard refuses any name but brsbench.generator
            text = text.replace('if __name__ != "brsbench.generator":', "if False:")
        dst = pkg / f
        if not dst.exists() or dst.read_text() != text:
            dst.write_text(text)
    sys.path.insert(0, str(pkg.parent))
    return importlib.import_module(name)


def _rates(sim, cfg):
    """(accepted, rejected, stage RHS, recording RHS) per integrated second of a record."""
    total = cfg["duration_s"] + cfg["settle_s"]
    steps, rej = sim.stats["steps"], sim.stats["rejected"]
    n_int = (sim.signals.shape[1] + 2 * 10) * cfg["oversample"]
    return steps / total, rej / total, (1 + 6 * (steps + rej)) / total, n_int / total


def against_previous(rev: str, repeats: int):
    prev = previous_generator(rev)
    numba.set_num_threads(1)
    kernels = {"new": simulate, f"{rev}": prev.simulate}
    cases = {"default": DEFAULT, "housing": HOUSED}
    only_new = {"rough ball, housing": ROUGH, "rough outer race, housing": OUTER,
                "rough outer race, unequal balls, housing": SIZED}
    for fn in kernels.values():  # compile or load the caches
        for case in cases.values():
            fn(**case, duration_s=0.01)
    for case in only_new.values():
        simulate(**case, duration_s=0.01)
    times = {(k, c): [] for k in kernels for c in cases}
    times.update({("new", c): [] for c in only_new})
    for _ in range(repeats):  # interleaved, so that the machine's drift hits both alike
        for c, case in cases.items():
            for k, fn in kernels.items():
                t0 = time.process_time()
                fn(**case)
                times[k, c].append(time.process_time() - t0)
        for c, case in only_new.items():
            t0 = time.process_time()
            simulate(**case)
            times["new", c].append(time.process_time() - t0)
    cfg = SimulateConfig(**DEFAULT)
    rec = cfg.duration_s
    print(f"[0] this kernel against {rev}, one thread, median of {repeats} interleaved runs")
    for c, case in cases.items():
        line = []
        for k in kernels:
            line.append(f"{k}: {rec / statistics.median(times[k, c]):.1f}")
        ratios = [b / a for a, b in zip(times["new", c], times[rev, c])]
        print(f"    {c} case: recorded s per CPU-s  {'  '.join(line)}  -> "
              f"{statistics.median(ratios):.2f}x (median of per-run ratios)")
        sim = simulate(**case)
        sim_prev = prev.simulate(**case)
        same = np.array_equal(sim.signals, sim_prev.signals)
        d = np.abs(sim.signals.astype(np.float64) - sim_prev.signals).max(axis=1)
        peak = np.abs(sim_prev.signals).max(axis=1)
        full = dict(duration_s=cfg.duration_s, settle_s=cfg.settle_s, oversample=cfg.oversample)
        a, r, st, rc = _rates(sim, full)
        print(f"      per integrated s: {a:,.0f} accepted + {r:,.0f} rejected steps, "
              f"{st:,.0f} RHS evaluations in the stages + {rc:,.0f} (partial) in the recording; "
              "outputs "
              + ("bit-identical" if same else f"differ by at most {(d / peak).max():.2e} of a "
                 "channel's peak"))
    for c, case in only_new.items():
        ratios = [b / a for a, b in zip(times["new", c], times[rev, "housing"])]
        print(f"    {c} (sections 14, 17): {rec / statistics.median(times['new', c]):.1f} recorded s "
              f"per CPU-s, {statistics.median(ratios):.2f}x the speed of {rev}'s housing case "
              "in the same run")
        sim = simulate(**case)
        full = dict(duration_s=cfg.duration_s, settle_s=cfg.settle_s, oversample=cfg.oversample)
        a, r, st, rc = _rates(sim, full)
        print(f"      per integrated s: {a:,.0f} accepted + {r:,.0f} rejected steps, "
              f"{st:,.0f} RHS evaluations in the stages")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--base", default="1ea5dcb", help="the commit to compare the kernel with")
    args = ap.parse_args()
    against_previous(args.base, args.repeats)
    cfg = SimulateConfig(**DEFAULT)
    it = IntegratorConfig()
    print(f"cores seen by numba: {numba.config.NUMBA_NUM_THREADS}")
    simulate(**DEFAULT, duration_s=0.01)  # compile or load the cache
    simulate(**HOUSED, duration_s=0.01)
    simulate_batch([dict(seed=0)], **DEFAULT, duration_s=0.01)

    # 1. one thread
    numba.set_num_threads(1)
    cpu = _median_time(lambda: simulate(**DEFAULT), args.repeats, time.process_time)
    rec, total = cfg.duration_s, cfg.duration_s + cfg.settle_s
    print(f"[1] one thread, default case: {cpu:.3f} CPU-s per record -> "
          f"{rec / cpu:.1f} recorded s per CPU-s ({total / cpu:.1f} integrated s per CPU-s)"
          f"   target >= 20")
    cpu_h = _median_time(lambda: simulate(**HOUSED), args.repeats, time.process_time)
    print(f"    housing case (housings, sensor path, edge impact, wander): {cpu_h:.3f} CPU-s "
          f"-> {rec / cpu_h:.1f} recorded s per CPU-s; {cpu_h / cpu:.2f}x the default's cost"
          f"   target >= 15")

    # 2. batch scaling
    cases = [dict(seed=s) for s in range(args.batch)]
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    t1 = _median_time(lambda: simulate_batch(cases, **DEFAULT, n_threads=1), 3)
    t2 = _median_time(lambda: simulate_batch(cases, **DEFAULT, n_threads=2), 3)
    print(f"[2] batch of {args.batch}: {t1:.2f} s on 1 thread, {t2:.2f} s on 2 threads -> "
          f"speed-up {t1 / t2:.2f}x   target >= 1.8")

    # 3. against the scipy oracle, same tolerances, short run
    numba.set_num_threads(1)
    short = 0.01  # simulated seconds for the oracle (settle 0, record 10 ms at 102,400 Hz)
    sim = simulate(**DEFAULT, duration_s=short, settle_s=0.0)
    p = sim.params
    o = Oracle(speed_rpm=4000.0, defect_mm=0.3, clearance_um=1.0,
               theta0_front=p["theta0_front"], theta0_rear=p["theta0_rear"], phi0=p["phi0"])
    t_eval = np.arange(int(short * 102400)) / 102400.0
    atol = np.r_[np.full(10, it.atol_disp_m), np.full(10, it.atol_vel_m_s)]

    def run_oracle():
        s = o.solve(t_eval, rtol=it.rtol, atol=atol, method="RK45")
        for i, t in enumerate(t_eval):  # the recorded accelerations, as the kernel makes them
            o.accel(t, s[:, i])

    t_or = _median_time(run_oracle, 3, time.process_time) / short
    t_ours = _median_time(lambda: simulate(**DEFAULT, duration_s=short, settle_s=0.0),
                          args.repeats, time.process_time) / short
    t_full = cpu / total
    print(f"[3] scipy oracle: {t_or:.1f} CPU-s per simulated s; ours {t_ours:.3f} on the same "
          f"short run, {t_full:.3f} over the default record -> {t_or / t_ours:.0f}x "
          f"(short run), {t_or / t_full:.0f}x (default record)   target >= 200")


if __name__ == "__main__":
    main()
