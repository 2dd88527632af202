"""``brsbench-bench``: train and evaluate one (model, task, split, seed); ``-m`` sweeps them."""

from __future__ import annotations

import inspect
import os

from hydra.utils import get_object, instantiate
from omegaconf import OmegaConf

from brsbench.models.benchmark import load, run as run_benchmark

from . import hydra_command


def build_estimator(node, **offered):
    """Instantiate a model config, passing each of ``offered`` (the run's ``seed``, the data's
    ``sample_rate_hz``) only where the target accepts it (by name, or through ``**kwargs``):
    any scikit-learn classifier or estimator with ``fit``/``predict_proba`` runs as it is."""
    target = get_object(node["_target_"])
    try:
        params = inspect.signature(target).parameters
    except (TypeError, ValueError):  # a builtin without a signature: offer nothing
        params = {}
    takes_all = any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values())
    given = set(node.keys())
    kwargs = {k: v for k, v in offered.items()
              if (k in params or takes_all) and k not in given}
    return instantiate(node, **kwargs)


def feature_cache(cfg) -> str | None:
    """The disk cache of features: ``<results_dir>/_feature_cache`` unless set; off with
    ``feature_cache=off``."""
    if cfg.feature_cache == "off":
        return None
    return cfg.feature_cache or os.path.join(cfg.results_dir, "_feature_cache")


def run(cfg) -> None:
    """``brsbench-bench``: train and evaluate one (model, task, split, seed); -m sweeps them."""
    conf = OmegaConf.to_container(cfg, resolve=True)
    _, _, meta, _ = load(cfg.data_dir)  # opened once: the harness reads the same cache
    estimator = build_estimator(cfg.model.estimator, seed=cfg.seed,
                                sample_rate_hz=meta["config"]["sample_rate_hz"])
    split = dict(conf["split"])
    name = split.pop("name")
    rec = run_benchmark(cfg.model.name, estimator, data_dir=cfg.data_dir,
                        results_dir=cfg.results_dir, task=cfg.task.name, split=name,
                        seed=cfg.seed, split_kwargs=split, config=conf, progress=True,
                        normalize=cfg.normalize, save_model=cfg.save_model,
                        split_seed=cfg.split_seed, n_threads=cfg.n_threads,
                        feature_cache=feature_cache(cfg),
                        max_train_windows=cfg.max_train_windows,
                        max_val_windows=cfg.max_val_windows)
    m = rec["metrics"]
    print(f"{rec['model']:>14} {rec['task']:>6} {rec['split']:>15} seed {rec['seed']}: "
          f"accuracy {m['accuracy']:.3f}, macro-F1 {m['macro_f1']:.3f}"
          + (f", AUROC {m['auroc']:.3f}" if "auroc" in m else f", MAE {m['mae_mm']:.3f} mm")
          + f" ({rec['train_seconds']:.1f} s training); macro-F1 95 % interval "
          f"[{m['ci95']['macro_f1'][0]:.3f}, {m['ci95']['macro_f1'][1]:.3f}] over "
          f"{rec['n_test_simulations']} test simulations")
    if "sim2real" in rec:
        r = rec["sim2real"]
        ctl = ", ".join(f"{k} {v['balanced_accuracy']:.3f}" for k, v in r["controls"].items())
        print(f"{'':>14} on {rec['test_dataset']['name']}: balanced accuracy "
              f"{r['model']['balanced_accuracy']:.3f}; controls {ctl}; "
              f"{'beats' if r['beats_controls'] else 'does NOT beat'} its controls; "
              f"recording votes {r['per_recording']['vote_accuracy']:.2f}")


main = hydra_command("bench", run)
