"""How a dataset's window kurtosis follows one of its randomised keys (docs/model.md section 18).

    brsbench-generate dataset=cwru out_dir=data/cwru_outer021 'sweep.defect_mm=[0.5334]' \\
        'sweep.defect_location=[outer]' sweep.n_draws=200 progress=false
    python scripts/kurtosis_by_key.py data/cwru_outer021 --key "sensor.zeta[0]" \\
        --edges 0.005 0.01 0.02 0.04 0.07 0.1

Per simulation, the median kurtosis of its windows (of the dataset's first channel); then
their 5th, 50th and 95th percentiles and largest, their Spearman correlation with the key's
label column, and their median between each pair of ``--edges``.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
from scipy.stats import spearmanr

from brsbench.analysis.spectra import time_statistics
from brsbench.datasets.read import dataset_meta, load_windows, open_dataset
from brsbench.datasets.splits import checked_randomized
from brsbench.datasets.sweep import label_column
from brsbench.errors import UserError


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("data_dir")
    ap.add_argument("--key", required=True, help="a randomised key, e.g. sensor.zeta[0]")
    ap.add_argument("--edges", type=float, nargs="*", default=[])
    args = ap.parse_args(argv)
    try:  # the dataset's shards verified against its manifest, as every reader does
        ds = open_dataset(args.data_dir)
        meta = dataset_meta(ds)
        column = label_column(args.key)
        drawn = [r["key"] for r in checked_randomized(meta.get("randomized"))]
        if args.key not in drawn:
            raise UserError(f"--key {args.key} is not randomised in {args.data_dir}; its "
                            f"randomised keys: {', '.join(drawn) or 'none'}")
        x, labels = load_windows(ds, meta["channels"][:1])
    except (UserError, OSError) as e:
        print(e, file=sys.stderr)
        return 2
    sims = labels.column("sim_id").to_numpy()
    values = labels.column(column).to_numpy()
    kurt_w = time_statistics(x[:, 0, :])["kurtosis"]
    kurt, value = [], []
    for sim in np.unique(sims):
        sel = sims == sim
        kurt.append(float(np.median(kurt_w[sel])))
        value.append(float(values[sel][0]))
    kurt, value = np.array(kurt), np.array(value)
    p5, p50, p95 = np.percentile(kurt, [5, 50, 95])
    print(f"{len(kurt)} simulations: median window kurtosis {p50:.1f}, central 90 % "
          f"{p5:.1f}-{p95:.1f}, largest {kurt.max():.1f} (at {args.key} = "
          f"{value[np.argmax(kurt)]:.4g})")
    print(f"Spearman with {args.key}: {spearmanr(value, kurt).statistic:+.2f}")
    for lo, hi in zip(args.edges[:-1], args.edges[1:]):
        sel = (value >= lo) & (value < hi)
        if sel.any():
            print(f"  {args.key} in [{lo:g}, {hi:g}): {sel.sum()} simulations, median "
                  f"{np.median(kurt[sel]):.1f}, largest {kurt[sel].max():.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
