"""``brsbench-bench``: train and evaluate one (model, task, split, seed); ``-m`` sweeps them."""

from __future__ import annotations

import inspect
import os

from hydra.utils import get_object, instantiate
from omegaconf import OmegaConf

from brsbench.config import BenchConfig, load as load_config
from brsbench.models.benchmark import (RunSpec, check_model_name, check_split_keys, execute,
                                       load)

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


def _check_groups(cfg: BenchConfig) -> None:
    """The config groups a run needs, of the shapes ``conf/model``, ``conf/task`` and
    ``conf/split`` give them."""
    from brsbench.errors import invalid

    if cfg.data_dir in ("", "???"):
        raise invalid("data_dir", cfg.data_dir, "the path of a dataset",
                      "pass data_dir=<a dataset made by brsbench-generate>")
    for group, fields in (("model", ("name", "estimator")), ("task", ("name",)),
                          ("split", ("name",))):
        node = getattr(cfg, group)
        if not isinstance(node, dict) or any(f not in node for f in fields):
            raise invalid(group, node, f"a mapping with {list(fields)}",
                          f"choose one of conf/{group}/ ({group}=<name>)")
    check_model_name(cfg.model["name"])  # before anything is read
    check_split_keys(cfg.split)
    est = cfg.model["estimator"]
    if not isinstance(est, dict) or "_target_" not in est:
        raise invalid("model.estimator", est, "a mapping with a _target_",
                      "see conf/model/*.yaml for the shape of a model config")


def run(cfg) -> None:
    """``brsbench-bench``: train and evaluate one (model, task, split, seed); -m sweeps them."""
    conf = OmegaConf.to_container(cfg, resolve=True, throw_on_missing=False)
    # every key of the run typed and range-checked (seed, split_seed, n_threads, the
    # subsample sizes) before anything is read: a bad value is named with its fix
    cfg = load_config(BenchConfig, conf)
    _check_groups(cfg)
    _, _, meta, _ = load(cfg.data_dir)  # opened once: the harness reads the same cache
    estimator = build_estimator(OmegaConf.create(cfg.model["estimator"]), seed=cfg.seed,
                                sample_rate_hz=meta["config"]["sample_rate_hz"])
    spec = RunSpec.from_config(cfg, conf, feature_cache=feature_cache(cfg))
    rec = execute(spec, estimator).to_dict()
    m = rec["metrics"]
    print(f"{rec['model']:>14} {rec['task']:>6} {rec['split']:>15} seed {rec['seed']}: "
          f"accuracy {m['accuracy']:.3f}, macro-F1 {m['macro_f1']:.3f}"
          + (f", AUROC {m['auroc']:.3f}" if "auroc" in m else
             f", MAE {m['mae_mm']:.3f} mm" if "mae_mm" in m else
             f", balanced accuracy {m['balanced_accuracy']:.3f}")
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
        h = (r.get("corrected") or {}).get("history")
        if h:  # a named history: the alarm it sets, and the figure the history pick reads
            fig = h.get("auroc_against_target")
            print(f"{'':>14} under the history threshold: balanced accuracy "
                  f"{h['balanced_accuracy']:.3f}"
                  + (f"; the history's AUROC against the machine's other "
                     f"{h.get('auroc_windows')} windows (no label read) {fig:.3f}"
                     if fig is not None else ""))
    present, classes = m.get("classes_present"), rec["class_names"]
    if present is not None and present < len(classes):
        print(f"{'':>14} note: the test windows hold {present} of the {len(classes)} classes "
              f"{classes}: balanced accuracy and macro-F1 average the classes present only "
              "(a test set of one class scores 1.000 by calling every window that class)")


main = hydra_command("bench", run)
