"""How optimistic a torch model's rig-shift validation score is for having chosen its epoch on
the same windows.

    python scripts/epoch_choice_optimism.py wdcnn_logenv detect 0 [--data data/cwru] \
        [--real data/cwru_real]

The validation simulations of ``split=sim2real`` (rig-shift) are split in two, every other
simulation of each class (by ``sim_id``): the model is trained as the bench trains it, its
epoch chosen on half A alone, and its balanced accuracy printed on A and on B, which its fit
never read. Where B reads as A does, the validation score the pick reads is not inflated by
the epoch's choice. Synthetic windows only: the real import ``--real`` is named because the
split asks for one, and never read (``validation_part`` builds the training and validation
parts alone).
"""

from __future__ import annotations

import argparse
import os
import sys

import torch
from hydra import compose, initialize_config_dir

from brsbench.cli.bench import build_estimator
from brsbench.config import register_configs
from brsbench.errors import USER_ERRORS
from brsbench.models.benchmark import every_other_simulation, validation_part
from brsbench.models.tasks import balanced_accuracy


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("model", help="a torch model of conf/model (wdcnn, wdcnn_logenv, ...)")
    ap.add_argument("task", choices=("detect", "size", "diagnose"))
    ap.add_argument("seed", type=int)
    ap.add_argument("--data", default="data/cwru", help="the synthetic dataset")
    ap.add_argument("--real", default="data/cwru_real", help="the real import (not read)")
    args = ap.parse_args(argv)
    register_configs()
    conf = os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, "conf")
    with initialize_config_dir(config_dir=os.path.abspath(conf), version_base=None):
        cfg = compose("bench", overrides=[f"model={args.model}", f"task={args.task}"])
    try:
        data = validation_part(args.data, args.real, args.task, args.seed, args.model)
    except USER_ERRORS as exc:
        print(exc, file=sys.stderr)
        return 2
    torch.set_num_threads(1)  # as the boards train (n_threads=1)
    y = data.y[data.val]
    # half A: the first validation simulation of each class and every other one after it
    a = ~every_other_simulation(data.rows(data.val), y)
    xv = data.x[data.val]
    est = build_estimator(cfg.model["estimator"], seed=args.seed,
                          sample_rate_hz=float(data.meta["config"]["sample_rate_hz"]))
    if "validation" not in getattr(est, "brsbench_inputs", ()):
        print(f"{args.model} does not choose an epoch on validation windows", file=sys.stderr)
        return 2
    est.fit(data.x[data.train], data.y[data.train], X_val=xv[a], y_val=y[a])
    for name, m in (("A, its epoch chosen here", a), ("B, never read in fit", ~a)):
        pred = est.classes_[est.predict_proba(xv[m]).argmax(axis=1)]
        print(f"{args.model} {args.task} seed {args.seed}, validation half {name}: balanced "
              f"accuracy {balanced_accuracy(y[m], pred):.3f} on {int(m.sum())} windows")
    print(f"epoch chosen: {est.best_epoch_} of {len(est.history_)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
