"""What verification on read costs: opening a dataset with every shard's sha256 checked against
the manifest (a process that hashes them all, and one that finds them remembered from an
earlier process), against opening it with sizes and footers only, and the whole load beside.

    python scripts/bench_read.py data/benchmark [--repeats 3]

Each repeat runs in a fresh process; the figures are medians. "hashed" gives each process an
empty cache folder (``BRSBENCH_CACHE_DIR``), "remembered" one that an earlier process filled.
The page cache is warm after the first run, as it is for a dataset read again and again.
"""

from __future__ import annotations

import argparse
import json
import statistics
import os
import subprocess
import sys
import tempfile

PROBE = r"""
import json, sys, time
from brsbench.datasets import open_dataset
from brsbench.datasets.read import open_verified
from brsbench.models.benchmark import load
path, checksum = sys.argv[1], sys.argv[2] == "1"
t0 = time.perf_counter(); open_dataset(path, checksum=checksum); t_open = time.perf_counter() - t0
t0 = time.perf_counter(); load(path) if checksum else None; t_load = time.perf_counter() - t0
print(json.dumps({"open_s": t_open, "load_s": t_load}))
"""


def run(path: str, checksum: bool, cache: str | None = None) -> dict:
    env = {**os.environ, "BRSBENCH_CACHE_DIR": cache or tempfile.mkdtemp()}
    out = subprocess.run([sys.executable, "-c", PROBE, path, "1" if checksum else "0"],
                         capture_output=True, text=True, check=True, env=env)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data_dir")
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    with open(f"{a.data_dir}/manifest.json") as fh:
        man = json.load(fh)
    gib = sum(s["bytes"] for s in man["shards"]) / 2**30
    shared = tempfile.mkdtemp()
    run(a.data_dir, True, shared)  # fills the shared cache (and warms the page cache)
    reps = {"footers": [run(a.data_dir, False) for _ in range(a.repeats)],
            "hashed": [run(a.data_dir, True) for _ in range(a.repeats)],
            "remembered": [run(a.data_dir, True, shared) for _ in range(a.repeats)]}
    med = {k: statistics.median(r["open_s"] for r in v) for k, v in reps.items()}
    load_s = statistics.median(r["load_s"] for r in reps["hashed"])
    hashing = med["hashed"] - med["footers"]
    print(f"{man['name']}: {len(man['shards'])} shards, {gib:.2f} GiB, {man['rows']} windows "
          f"({os.cpu_count()} cores)")
    print(f"open, median of {a.repeats} processes: sizes and footers {med['footers']:.2f} s; "
          f"every sha256 hashed {med['hashed']:.2f} s (+{hashing:.2f} s, "
          f"{gib / max(hashing, 1e-9):.2f} GiB/s); sha256s remembered from an earlier process "
          f"{med['remembered']:.2f} s")
    print(f"the bench's load of the windows after the open: {load_s:.2f} s; hashing is "
          f"{100 * hashing / (load_s + med['hashed']):.0f} % of a first open + load")


if __name__ == "__main__":
    main()
