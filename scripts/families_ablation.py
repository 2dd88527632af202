"""What each part of ``envelope_families`` does on rig-shift validation (docs/model.md section 21).

    python scripts/families_ablation.py data/cwru [--real data/cwru_real] [--seed 0]
                                        [--task diagnose]

The five-line model (``envelope_lines``), then with the classes weighed equally, then each
line at its first three harmonics, then the BPFI and 2 BSF sidebands too (``envelope_families``),
then that model adapted by CORAL to the validation windows, their labels unread (as
``envelope_families_coral`` adapts to a real machine's; docs/model.md section 22), each
fitted on the ``split=sim2real`` training part of a synthetic dataset and scored on its
rig-shift validation part: balanced accuracy, and how many healthy validation windows each
calls healthy. Synthetic windows only: the split's test part, the real import ``--real``, is
checked as a board run checks it (a real import, sharing nothing with the synthetic set) and
never read (this script builds no test set), so the table may choose a model's parts.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import sklearn

from brsbench.errors import USER_ERRORS
from brsbench.models.benchmark import validation_part
from brsbench.models.classical import make_envelope_lines, needs_frequencies
from brsbench.models.coral import make_coral_lines
from brsbench.models.tasks import balanced_accuracy

FAMILIES = {"class_weight": "balanced", "harmonics": 3,
            "sidebands": (("bpfi", "fs"), ("fb", "fc"))}
#: each step's name, its make_envelope_lines keywords, and whether it adapts by CORAL to the
#: validation rigs' windows (their labels unread: envelope_families_coral, docs/model.md
#: section 22, with the shifted rigs standing for the new machine)
STEPS = (("envelope_lines", {}, False),
         ("+ classes weighed equally", {"class_weight": "balanced"}, False),
         ("+ three harmonics", {"class_weight": "balanced", "harmonics": 3}, False),
         ("+ sidebands (envelope_families)", FAMILIES, False),
         ("+ CORAL to the validation windows, unlabelled (envelope_families_coral)", FAMILIES,
          True))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("data_dir", help="a synthetic dataset (brsbench-generate)")
    ap.add_argument("--seed", type=int, default=0, help="the model's seed (default 0)")
    ap.add_argument("--real", default="data/cwru_real",
                    help="the real import the board tests on (checked, not read)")
    ap.add_argument("--task", default="diagnose", choices=("detect", "size", "diagnose"))
    args = ap.parse_args(argv)
    try:  # the split's test part, the real import, is named and checked, never read
        data = validation_part(args.data_dir, args.real, args.task, args.seed, "ablation")
    except USER_ERRORS as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    rate = float(data.labels["sample_rate_hz"][0])

    def freqs(model, ids):  # the label columns the model's lines are read at, as the bench's
        return np.stack([data.labels[c][ids] for c in needs_frequencies(model)], 1)

    yv = data.y[data.val]
    healthy = data.class_names.index("healthy") if "healthy" in data.class_names else None
    print(f"{args.data_dir}, task={args.task}, seed {args.seed}: {len(data.train)} training and "
          f"{len(yv)} rig-shift validation windows\n")
    print("| model | validation balanced accuracy | healthy windows called healthy |")
    print("|---|---|---|")
    with sklearn.config_context(enable_metadata_routing=True):
        for name, kw, coral in STEPS:
            make = make_coral_lines if coral else make_envelope_lines
            model = make(sample_rate_hz=rate, seed=args.seed, **kw)
            target = ({"X_target": data.x[data.val], "freqs_target": freqs(model, data.val)}
                      if coral else {})
            model.fit(data.x[data.train], data.y[data.train], freqs=freqs(model, data.train),
                      **target)
            pred = model.predict(data.x[data.val], freqs=freqs(model, data.val))
            called = ("-" if healthy is None else
                      f"{int(((pred == healthy) & (yv == healthy)).sum())} of "
                      f"{int((yv == healthy).sum())}")
            print(f"| {name} | {balanced_accuracy(yv, pred):.3f} | {called} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
