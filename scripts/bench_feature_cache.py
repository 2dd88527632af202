"""The feature cache's effect on a grid, printed in one run (figures for the README).

Runs the feature models of the board on one dataset, task detect, split iid, seed 0, each as
its own process (as a launcher runs them), twice: with the disk cache off, then with a fresh
cache (the first model computes the features, the others read them). Usage:
    python scripts/bench_feature_cache.py [DATA_DIR] [--repeats N]
"""

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

MODELS = ["random_forest", "svm", "knn", "gboost", "logreg", "rms_kurtosis",
          "envelope_rule", "majority"]


def grid(data: str, cache: str) -> float:
    bench = str(Path(sys.executable).parent / "brsbench-bench")
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as out:
        for m in MODELS:
            subprocess.run([bench, f"data_dir={data}", f"model={m}", f"results_dir={out}",
                            f"feature_cache={cache if cache != 'fresh' else out + '/cache'}"],
                           check=True, capture_output=True)
    return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("data", nargs="?", default="data/small")
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    off = [grid(a.data, "off") for _ in range(a.repeats)]
    on = [grid(a.data, "fresh") for _ in range(a.repeats)]
    print(f"{len(MODELS)} feature models, one process each, on {a.data}: "
          f"{statistics.median(off):.1f} s without the cache, {statistics.median(on):.1f} s with "
          f"a fresh one (median of {a.repeats}) -> {statistics.median(off) / statistics.median(on):.2f}x")


if __name__ == "__main__":
    main()
