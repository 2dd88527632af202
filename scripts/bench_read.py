"""What verification on read costs: opening a dataset with every shard's sha256 checked against
the manifest, against opening it with sizes and footers only, and the whole load beside both.

    python scripts/bench_read.py data/benchmark [--repeats 3]

Each repeat runs in a fresh process (the sha256 is computed once per file and process, so a
second open in one process costs nothing); the figures are medians. The page cache is warm after
the first repeat, as it is for a dataset read again and again; the first repeat is printed
apart.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys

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


def run(path: str, checksum: bool) -> dict:
    out = subprocess.run([sys.executable, "-c", PROBE, path, "1" if checksum else "0"],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data_dir")
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    with open(f"{a.data_dir}/manifest.json") as fh:
        man = json.load(fh)
    gib = sum(s["bytes"] for s in man["shards"]) / 2**30
    first = {c: run(a.data_dir, c) for c in (False, True)}
    reps = {c: [run(a.data_dir, c) for _ in range(a.repeats)] for c in (False, True)}
    med = {c: statistics.median(r["open_s"] for r in reps[c]) for c in reps}
    load_s = statistics.median(r["load_s"] for r in reps[True])
    print(f"{man['name']}: {len(man['shards'])} shards, {gib:.2f} GiB, {man['rows']} windows")
    print(f"first open (cold cache): sizes and footers {first[False]['open_s']:.2f} s, "
          f"with sha256 {first[True]['open_s']:.2f} s")
    print(f"open, median of {a.repeats}: sizes and footers {med[False]:.2f} s, with sha256 "
          f"{med[True]:.2f} s ({med[True] - med[False]:.2f} s for the hashes, "
          f"{gib / max(med[True] - med[False], 1e-9):.2f} GiB/s)")
    print(f"the bench's whole load after a verified open (windows into memory): {load_s:.2f} s; "
          f"the verification is {100 * (med[True] - med[False]) / (load_s + med[True]):.0f} % of "
          "open + load")


if __name__ == "__main__":
    main()
