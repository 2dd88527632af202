"""Dataset generation and reading speed, printed in one run (figures for the README).

1. Generation against the bare simulator: the same simulations (the `small` preset's recording,
   its five SNRs) written as a dataset, and simulated alone with ``simulate_batch`` in the same
   batches on the same threads. The difference is what noise, windowing, Parquet writing,
   checksums, the manifest and the card cost; the target is under 10 % of simulation time.
2. The torch reader's windows per second on one core (torch and Arrow on one thread): single
   windows through a DataLoader with batch_size=256 (per-item collation), and ready batches
   from ``ShardedWindows(batch_size=256)``, each read from the Parquet shards and from the
   reader's Arrow cache. Target: 50,000 windows of 2 x 2048 float32 per s.

Medians of several runs. Usage: python scripts/bench_generate.py [--sims 48] [--repeats 3]
"""

import argparse
import os
import shutil
import statistics
import tempfile
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import pyarrow as pa  # noqa: E402
import torch  # noqa: E402
from torch.utils.data import DataLoader  # noqa: E402

from brsbench.datasets import write_dataset  # noqa: E402
from brsbench.datasets.sweep import build_points  # noqa: E402
from brsbench.datasets.torch import ShardedWindows  # noqa: E402
from brsbench.datasets.write import simulate_kwargs, to_generate_config  # noqa: E402
from brsbench.generator import simulate_batch  # noqa: E402


def _config(out_dir, n_sims):
    speeds = [2000.0, 3000.0, 4000.0, 5000.0, 6000.0, 8000.0]
    n_speeds = max(1, n_sims // 4)
    return dict(name="bench", out_dir=out_dir, duration_s=0.96, progress=False,
                sweep={"speed_rpm": [speeds[i % 6] + 10.0 * (i // 6) for i in range(n_speeds)],
                       "defect_mm": [0.0, 0.15, 0.3, 0.6], "clearance_um": [1.0],
                       "snr_db": [float("inf"), 10.0, 4.0, 0.0, -4.0]},
                shard={"count": 2}, batch_size=8)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sims", type=int, default=48)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="brsbench-bench-")
    try:
        conf = _config(os.path.join(tmp, "warm"), 8)
        write_dataset(**conf)  # compile or load the kernels' cache

        cfg = to_generate_config(**_config("unused", args.sims))
        points = build_points(cfg)
        kwargs = simulate_kwargs(cfg)
        shards = [[p for p in points if p.sim_id % 2 == i] for i in range(2)]

        def bare():
            for mine in shards:
                for s in range(0, len(mine), cfg.batch_size):
                    simulate_batch([dict(speed_rpm=p.speed_actual_rpm, defect_mm=p.defect_mm,
                                         clearance_um=p.clearance_um, seed=p.seed)
                                    for p in mine[s:s + cfg.batch_size]], **kwargs)

        t_sim, t_gen, c_sim, c_gen = [], [], [], []
        for r in range(args.repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            bare()
            t_sim.append(time.perf_counter() - t0)
            c_sim.append(time.process_time() - c0)
            out = os.path.join(tmp, f"run{r}")
            t0, c0 = time.perf_counter(), time.process_time()
            report = write_dataset(**_config(out, args.sims))
            t_gen.append(time.perf_counter() - t0)
            c_gen.append(time.process_time() - c0)
        ts, tg = statistics.median(t_sim), statistics.median(t_gen)
        cs, cg = statistics.median(c_sim), statistics.median(c_gen)
        print(f"[1] {len(points)} simulations x 5 SNRs = {report.rows} windows: simulate_batch "
              f"{ts:.2f} s ({cs:.2f} CPU-s), write_dataset {tg:.2f} s ({cg:.2f} CPU-s) -> "
              f"writing, noise and windowing cost {100 * (cg - cs) / cs:.1f} % of the simulation's "
              f"CPU time, {100 * (tg - ts) / ts:.1f} % of its wall time   target < 10 %")

        torch.set_num_threads(1)
        pa.set_cpu_count(1)
        pa.set_io_thread_count(1)
        path = os.path.join(tmp, "run0")

        def rate(make_iter, n_epochs=5):
            rates = []
            for _ in range(n_epochs):
                n, t0 = 0, time.perf_counter()
                for x, _ in make_iter():
                    n += x.shape[0] if x.dim() == 3 else 1
                rates.append(n / (time.perf_counter() - t0))
            return statistics.median(rates), n

        per_item, n = rate(lambda: DataLoader(ShardedWindows(path), batch_size=256,
                                              num_workers=0))
        batched, _ = rate(lambda: ShardedWindows(path, batch_size=256))
        cache = os.path.join(tmp, "cache")
        list(ShardedWindows(path, batch_size=256, cache_dir=cache))  # decode once
        cached_items, _ = rate(lambda: DataLoader(ShardedWindows(path, cache_dir=cache),
                                                  batch_size=256, num_workers=0))
        cached, _ = rate(lambda: ShardedWindows(path, batch_size=256, cache_dir=cache))
        x, _ = next(iter(ShardedWindows(path, batch_size=256)))
        assert x.dtype == torch.float32 and tuple(x.shape[1:]) == (2, 2048)
        print(f"[2] torch reader, one core, {n} windows of 2 x 2048 float32   target >= 50,000\n"
              f"    from Parquet: {per_item:,.0f} windows/s through DataLoader(batch_size=256), "
              f"{batched:,.0f} windows/s as ready batches\n"
              f"    from the Arrow cache (cache_dir=, mapped): {cached_items:,.0f} windows/s "
              f"through DataLoader(batch_size=256), {cached:,.0f} windows/s as ready batches")
        size = sum(s.stat().st_size for s in os.scandir(os.path.join(path, "data")))
        print(f"    dataset on disk: {size / 2**20:.1f} MiB for {n} windows "
              f"({size / n / 1024:.1f} KiB per window; raw float32 is 16 KiB)")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
