"""The leaderboard of the `benchmark` preset (216,000 windows): every model on every split.

    python scripts/run_benchmark_board.py [DATA_DIR] [RESULTS_DIR]   # or: make board-benchmark
    python scripts/run_benchmark_board.py --plan                      # the order, nothing run

Every model on every split at seed 0, and seeds 1-2 on iid for every model whose fit depends on
its seed but the forest without the frequency lines (``--seeds 0,1,2`` gives the feature
models every seed everywhere instead), on the fixed test sets (split_seed 0, never subsampled):

- torch models: a random 10,000 of the ~130,000 training windows and 3,000 of the ~43,000
  validation windows (max_train_windows / max_val_windows, in each record);
- the RBF SVM: 20,000 training windows (its fit is quadratic);
- every other feature model: every training window.

The runs (145 at seed 0) go to ``--workers`` processes (2: one a core) of one thread each, as
one queue, longest first by each run's expected time (``--costs``: a runs.csv whose runs'
wall or training seconds give it, by default the published board's), so that neither core
waits at the end while the other finishes a fixed share; each worker reads the dataset once
and keeps its feature stages (and ``RESULTS_DIR/_feature_cache`` keeps them across
processes). What runs is what ``brsbench-bench`` runs, record for record: a run's result does
not depend on the process or order it ran in. A failed run is reported and the others go
on; the exit status is 1 when any failed. Then ``brsbench-leaderboard RESULTS_DIR`` and the
wall time: the board's, and what the same runs' measured times would have taken as the two
fixed streams this board used to run in (the torch models and the SVM in one, every other
feature model in the other, a process per ``brsbench-bench -m`` sweep reading the dataset
again).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import multiprocessing
import os
import sys
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PUBLISHED = ROOT / "docs" / "results" / "benchmark" / "runs.csv"

NETS = ("wdcnn_logenv", "wdcnn", "resnet1d", "wdcnn_logenv_speed")
FEATURE_MODELS = ("majority", "rms_kurtosis", "logreg", "envelope_rule", "knn", "gboost",
                  "random_forest_nofreq", "random_forest")
SPLITS = {"detect": ("iid", "size_shift", "speed_shift", "noise_shift", "clearance_shift"),
          "size": ("iid", "speed_shift", "noise_shift", "clearance_shift")}
NET_SUBSAMPLE = ("max_train_windows=10000", "max_val_windows=3000")
SVM_SUBSAMPLE = ("max_train_windows=20000",)


@dataclass(frozen=True)
class Job:
    """One run of ``brsbench-bench``, and the fixed stream and sweep (one process of the old
    two-stream script) it used to run in."""

    model: str
    task: str
    split: str
    seed: int
    settings: tuple[str, ...] = ()
    stream: str = "features"
    sweep: int = 0

    def overrides(self, data_dir: str, results_dir: str) -> list[str]:
        return [f"data_dir={data_dir}", f"results_dir={results_dir}", "n_threads=1",
                *self.settings, f"task={self.task}", f"split={self.split}",
                f"seed={self.seed}", f"model={self.model}"]

    @property
    def key(self) -> tuple[str, str, str, int]:
        return (self.model, self.task, self.split, self.seed)

    def __str__(self) -> str:
        return f"{self.model} {self.task}/{self.split} seed {self.seed}"


def board_jobs(seeds: tuple[int, ...] = (0,)) -> list[Job]:
    """The board's runs, in the order (and sweeps) the two-stream script ran them."""
    jobs: list[Job] = []
    sweep = iter(range(1000))

    def add(models, tasks, splits, seeds_, settings, stream):
        k = next(sweep)
        for task in tasks:
            for split in (SPLITS[task] if splits is None else splits):
                for seed in seeds_:
                    for model in models:
                        jobs.append(Job(model, task, split, seed, settings, stream, k))

    add(NETS, ["detect"], None, [0], NET_SUBSAMPLE, "torch")
    add(NETS, ["size"], None, [0], NET_SUBSAMPLE, "torch")
    add(["svm"], ["detect"], None, seeds, SVM_SUBSAMPLE, "torch")
    add(["svm"], ["size"], None, seeds, SVM_SUBSAMPLE, "torch")
    # seeds 1-2 on iid for every model whose fit depends on its seed (but the forest without
    # the frequency lines); the majority, RMS-kurtosis, logreg, envelope-rule and k-NN fits
    # do not depend on it
    add(NETS, ["detect", "size"], ["iid"], [1, 2], NET_SUBSAMPLE, "torch")
    if tuple(seeds) == (0,):  # with seeds 0,1,2 the feature models have them everywhere
        add(["gboost", "random_forest"], ["detect", "size"], ["iid"], [1, 2], (), "torch")
        add(["svm"], ["detect", "size"], ["iid"], [1, 2], SVM_SUBSAMPLE, "torch")
    add(FEATURE_MODELS, ["detect"], None, seeds, (), "features")
    add(FEATURE_MODELS, ["size"], None, seeds, (), "features")
    return jobs


def expected_seconds(jobs: list[Job], runs_csv: str | os.PathLike | None) -> dict:
    """Each job's expected seconds from a runs.csv (``brsbench-leaderboard`` writes it): the
    mean over its (model, task, split)'s runs of their wall time (``wall_total_s`` less the
    reading) where recorded, else of training plus inference; a job it lacks gets its
    model's mean, and a model it lacks the longest of all (run early: it may be long)."""
    import pandas as pd

    runs = None
    if runs_csv is not None and os.path.exists(runs_csv):
        runs = pd.read_csv(runs_csv)
    if runs is None or runs.empty:
        return {j.key: 1.0 for j in jobs}
    secs = runs.train_seconds + runs.n_test / runs.inference_windows_per_second
    if "wall_total_s" in runs:
        wall = runs.wall_total_s - runs.get("wall_load_s", 0.0)
        secs = wall.where(wall.notna(), secs)
    runs = runs.assign(secs=secs)
    by_cell = runs.groupby(["model", "task", "split"]).secs.mean().to_dict()
    by_model = runs.groupby("model").secs.mean().to_dict()
    longest = float(runs.secs.max())
    return {j.key: float(by_cell.get((j.model, j.task, j.split),
                                     by_model.get(j.model, longest))) for j in jobs}


def longest_first(jobs: list[Job], cost: dict) -> list[Job]:
    """The queue: longest expected first (ties in the board's own order)."""
    return sorted(jobs, key=lambda j: -cost[j.key])


def queue_wall(order: list[Job], cost: dict, workers: int) -> float:
    """The wall time of ``order`` on ``workers`` workers taking the next job when free."""
    free = [0.0] * workers
    for j in order:
        i = free.index(min(free))
        free[i] += cost[j.key]
    return max(free)


def streams_wall(jobs: list[Job], cost: dict, load_s: float = 0.0) -> dict[str, float]:
    """The two fixed streams' wall times for these costs: each stream's jobs one after the
    other, and ``load_s`` more for each sweep (a process that reads the dataset again)."""
    out: dict[str, float] = {}
    for stream in sorted({j.stream for j in jobs}):
        mine = [j for j in jobs if j.stream == stream]
        out[stream] = sum(cost[j.key] for j in mine) + load_s * len({j.sweep for j in mine})
    return out


def _worker_init() -> None:
    import warnings

    warnings.filterwarnings("ignore", category=UserWarning, module="sklearn")


def _run(args: tuple[list[str], str]) -> tuple[str, str | None, float]:
    """One job in this worker process, as ``brsbench-bench`` runs it."""
    overrides, name = args
    from brsbench.cli.bench import main

    t0 = time.perf_counter()
    try:
        main(overrides)
        failed = None
    except SystemExit as exit_:  # a user error, printed on stderr as one line
        failed = None if exit_.code in (0, None) else f"exit status {exit_.code}"
    except Exception:  # noqa: BLE001 (a bug: its traceback, and the queue goes on)
        failed = traceback.format_exc()
    return name, failed, time.perf_counter() - t0


def _record(results_dir: str, job: Job) -> dict | None:
    from brsbench.models.benchmark import result_path

    try:
        with open(result_path(results_dir, job.task, job.split, job.model, job.seed)) as fh:
            return json.load(fh)
    except (OSError, ValueError):
        return None


def run_board(jobs: list[Job], cost: dict, data_dir: str, results_dir: str,
              workers: int) -> tuple[list[str], float]:
    """Run ``jobs`` longest first on ``workers`` processes; (failed jobs, wall seconds)."""
    order = longest_first(jobs, cost)
    failed: list[str] = []
    t0 = time.perf_counter()
    ctx = multiprocessing.get_context("spawn")  # no state from this process: torch, threads
    with cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                                initializer=_worker_init) as pool:
        futures = [pool.submit(_run, (j.overrides(data_dir, results_dir), str(j)))
                   for j in order]
        names = {f: str(j) for f, j in zip(futures, order)}
        for done, fut in enumerate(cf.as_completed(futures), 1):
            try:
                name, err, secs = fut.result()
            except Exception as died:  # noqa: BLE001 (a worker killed, by memory say)
                name, err, secs = names[fut], f"{type(died).__name__}: {died}", 0.0
            if err:
                failed.append(name)
                print(f"[{done}/{len(order)}] FAILED {name}: {err}", file=sys.stderr,
                      flush=True)
            else:
                print(f"[{done}/{len(order)}] {name}: {secs:.0f} s, "
                      f"{(time.perf_counter() - t0) / 60:.1f} min in", flush=True)
    return failed, time.perf_counter() - t0


def measured(jobs: list[Job], results_dir: str) -> tuple[dict, float]:
    """Each job's wall seconds from its record's ``timing`` (less the reading), and the mean
    reading time of the runs that read the dataset."""
    cost, loads = {}, []
    for j in jobs:
        t = (_record(results_dir, j) or {}).get("timing") or {}
        if "total_s" in t:
            cost[j.key] = t["total_s"] - t.get("load_s", 0.0)
            if t.get("load_s", 0.0) > 1.0:
                loads.append(t["load_s"])
    return cost, (sum(loads) / len(loads) if loads else 0.0)


def _parse_seeds(text: str) -> tuple[int, ...]:
    try:
        seeds = tuple(int(s) for s in text.split(","))
    except ValueError:
        seeds = ()
    if not seeds or any(s < 0 for s in seeds) or seeds[0] != 0:
        raise argparse.ArgumentTypeError(
            f"--seeds must be a comma-separated list of seeds from 0, like 0 or 0,1,2; got "
            f"{text!r}")
    return seeds


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("data_dir", nargs="?", default="data/benchmark")
    ap.add_argument("results_dir", nargs="?", default="results/benchmark")
    ap.add_argument("--workers", type=int, default=2,
                    help="worker processes of one thread each (default 2, one a core)")
    ap.add_argument("--seeds", type=_parse_seeds, default=(0,),
                    help="0 (default) or 0,1,2: the feature models at every seed everywhere")
    ap.add_argument("--costs", default=str(PUBLISHED),
                    help="a runs.csv whose runs' seconds order the queue (default: the "
                         "published board's)")
    ap.add_argument("--models", default=None,
                    help="only these models (comma-separated): a part of the board")
    ap.add_argument("--plan", action="store_true",
                    help="print the queue and its expected wall time; run nothing")
    a = ap.parse_args(argv)
    if a.workers < 1:
        ap.error(f"--workers must be at least 1, got {a.workers}")
    jobs = board_jobs(a.seeds)
    if a.models:
        wanted = a.models.split(",")
        unknown = sorted(set(wanted) - {j.model for j in jobs})
        if unknown:
            ap.error(f"--models: {unknown} are not on this board; choose from "
                     f"{sorted({j.model for j in jobs})}")
        jobs = [j for j in jobs if j.model in wanted]
    cost = expected_seconds(jobs, a.costs)
    order = longest_first(jobs, cost)
    plan = queue_wall(order, cost, a.workers)
    old = streams_wall(jobs, cost)
    print(f"{len(jobs)} runs on {a.workers} workers, longest first: expected "
          f"{plan / 60:.0f} min by {a.costs} (the two fixed streams: "
          + ", ".join(f"{k} {v / 60:.0f}" for k, v in old.items()) + " min)", flush=True)
    if a.plan:
        for j in order:
            print(f"{cost[j.key]:8.0f} s  {j}")
        return 0
    if not os.path.isdir(a.data_dir):
        print(f"error: data_dir {a.data_dir!r} is not a dataset folder; generate it with "
              f"brsbench-generate dataset=benchmark out_dir={a.data_dir}", file=sys.stderr)
        return 2
    failed, wall = run_board(jobs, cost, a.data_dir, a.results_dir, a.workers)
    got, load_s = measured([j for j in jobs if str(j) not in failed], a.results_dir)
    ran = [j for j in jobs if j.key in got]
    print(f"\nboard: {len(ran)} of {len(jobs)} runs in {wall / 60:.1f} min on {a.workers} "
          f"workers ({sum(got.values()) / 60:.1f} min of runs, reading the dataset "
          f"{load_s:.0f} s per worker)")
    if len(ran) == len(jobs):
        old = streams_wall(jobs, got, load_s)
        print("the same runs as the two fixed streams: " + ", ".join(
            f"{k} {v / 60:.1f} min" for k, v in old.items())
              + f", so {max(old.values()) / 60:.1f} min of wall time")
    if failed:
        print(f"{len(failed)} runs failed: " + "; ".join(failed), file=sys.stderr)
        return 1
    from brsbench.cli.leaderboard import main as leaderboard

    try:
        leaderboard([a.results_dir])
    except SystemExit as exit_:
        return exit_.code or 0
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
