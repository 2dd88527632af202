"""Trained models that travel: saved beside their results, loaded without executing code, and
applied to any dataset whose recording they were trained on.

A saved model is a folder ``<results>.model/`` holding ``model.json`` (what it is, what it
was trained on: task, classes, sample rate, window, channels, normalisation, the frequency
columns it reads; the library versions) and its fitted state: ``weights.pt`` (a torch state
dict, loaded with ``weights_only=True``) for the torch models, ``estimator.skops`` (scikit-
learn's own objects in skops' format, which loads without running pickled code) for the
rest. ``load_model`` accepts only the types of brsbench, scikit-learn, numpy and scipy from a
skops file, and refuses any other by name.
"""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np

from brsbench.files import atomic_path, write_json_atomic

FORMAT = "brsbench-model"
#: modules whose types a saved scikit-learn model may hold
TRUSTED_PREFIXES = ("brsbench.", "sklearn.", "numpy.", "scipy.", "builtins.", "collections.")


def versions() -> dict:
    import sklearn

    out = {"numpy": np.__version__, "scikit-learn": sklearn.__version__}
    for name in ("torch", "skops"):
        try:
            out[name] = __import__(name).__version__
        except ImportError:
            pass
    import brsbench

    out["brsbench"] = brsbench.__version__
    return out


def model_dir_of(results_path: str) -> str:
    """The model folder of a results JSON (``.../seed0.json`` -> ``.../seed0.model``), or the
    folder itself."""
    if results_path.endswith(".json"):
        return results_path[:-len(".json")] + ".model"
    return results_path


def save_model(estimator: Any, model_dir: str, info: dict) -> str:
    """Write a fitted estimator and its description (``info``: task, class names, sample
    rate, window, channels, normalisation, frequency columns) to ``model_dir``."""
    from .training import TorchClassifier

    os.makedirs(model_dir, exist_ok=True)
    desc = {"format": FORMAT, **info, "versions": versions()}
    if isinstance(estimator, TorchClassifier):
        import torch

        state, weights = estimator.export_state()
        with atomic_path(os.path.join(model_dir, "weights.pt")) as tmp:
            torch.save(weights, tmp)
        desc.update(kind="torch", torch=state)
    else:
        import skops.io as sio

        with atomic_path(os.path.join(model_dir, "estimator.skops")) as tmp:
            sio.dump(estimator, tmp)
        desc.update(kind="sklearn", classes=np.asarray(estimator.classes_).tolist())
    write_json_atomic(os.path.join(model_dir, "model.json"), desc)  # last: marks it complete
    return model_dir


def load_model(path: str) -> tuple[Any, dict]:
    """``(estimator, description)`` of a saved model (its folder or its results JSON)."""
    model_dir = model_dir_of(path)
    meta_path = os.path.join(model_dir, "model.json")
    if not os.path.isfile(meta_path):
        raise FileNotFoundError(f"{meta_path}: no saved model; train it with "
                                "brsbench-bench ... save_model=true")
    with open(meta_path) as fh:
        desc = json.load(fh)
    if desc.get("format") != FORMAT:
        raise ValueError(f"{meta_path} is not a brsbench model (format {desc.get('format')!r})")
    if desc["kind"] == "torch":
        import torch

        from .training import TorchClassifier

        weights = torch.load(os.path.join(model_dir, "weights.pt"), weights_only=True,
                             map_location="cpu")
        return TorchClassifier.from_state(desc["torch"], weights), desc
    import skops.io as sio

    file = os.path.join(model_dir, "estimator.skops")
    untrusted = sio.get_untrusted_types(file=file)
    refused = [t for t in untrusted if not t.startswith(TRUSTED_PREFIXES)]
    if refused:
        raise ValueError(f"{file} holds types outside brsbench, scikit-learn, numpy and scipy: "
                         f"{refused}; load it with skops.io.load yourself if you trust them")
    return sio.load(file, trusted=untrusted), desc


def check_compatible(desc: dict, meta: dict, data_dir: str) -> None:
    """Refuse a dataset whose sample rate, window or channels the model was not trained on."""
    rate = float(meta["config"]["sample_rate_hz"])
    if abs(rate - desc["sample_rate_hz"]) > 1e-9 * rate:
        raise ValueError(f"{data_dir} is sampled at {rate:g} Hz and the model was trained at "
                         f"{desc['sample_rate_hz']:g} Hz; import or generate the data at "
                         f"sample_rate_hz={desc['sample_rate_hz']:g}")
    if int(meta["window"]) != desc["window"]:
        raise ValueError(f"{data_dir} has windows of {meta['window']} samples and the model "
                         f"takes {desc['window']}; re-cut the data with window={desc['window']}")
    missing = [c for c in desc["channels"] if c not in meta["channels"]]
    if missing:
        raise ValueError(f"{data_dir} has channels {meta['channels']}, and the model reads "
                         f"{desc['channels']}; record or import {missing} (a real sensor's "
                         "signal goes under the housing channel it stands for, e.g. "
                         "channel=acc_yh4)")


def predict_dataset(path: str, data_dir: str, adabn: bool = False) -> tuple[dict, dict]:
    """Apply a saved model to every window of ``data_dir``: ``(columns, summary)``.

    ``columns``: per window its keys (``sim_id``, ``window_index``, ``recording`` where the
    dataset has it), its labels, one probability column per class (``p_<class>``) and the
    predicted class. ``summary``: per recording (``sim_id``) the share of its windows given to
    each class and the majority vote, and where the labels hold the model's classes, the
    windows' balanced accuracy. ``adabn``: re-estimate a torch model's batch-norm statistics
    on these windows first."""
    from .benchmark import inputs, load
    from .sim2real import per_recording
    from .tasks import balanced_accuracy, class_of

    est, desc = load_model(path)
    _, labels, meta, manifest = load(data_dir)
    check_compatible(desc, meta, data_dir)
    x = inputs(data_dir, desc["normalize"])
    x = x[:, [list(meta["channels"]).index(c) for c in desc["channels"]]]
    kw = ({"freqs": np.stack([labels[c] for c in desc["frequency_columns"]], 1)}
          if desc["frequency_columns"] else {})
    if getattr(est, "speed_input", False):
        kw["speed"] = np.asarray(labels["fs_hz"])
    if adabn:
        if not hasattr(est, "adapt"):
            raise ValueError(f"adabn=true needs a torch model; {desc['model']} has no "
                             "batch-norm statistics to re-estimate")
        est.adapt(x, **({"speed": kw["speed"]} if "speed" in kw else {}))
    import sklearn

    with sklearn.config_context(enable_metadata_routing=True):
        proba = est.predict_proba(x, **kw)
    names = desc["class_names"]
    full = np.zeros((len(x), len(names)))
    full[:, np.asarray(est.classes_)] = proba
    pred = full.argmax(axis=1)
    cols = {k: np.asarray(labels[k]) for k in ("sim_id", "window_index", "recording",
                                                "condition", "defect", "defect_mm")
            if k in labels}
    cols.update({f"p_{n}": full[:, i] for i, n in enumerate(names)})
    cols["predicted"] = np.asarray(names, dtype=object)[pred]
    recording = np.asarray(labels.get("recording", labels["sim_id"]))
    truth = class_of(desc["task"], labels, desc.get("class_sizes_mm"))
    summary = {"model": desc["model"], "task": desc["task"], "data_dir": data_dir,
               "dataset": {"name": manifest["name"], "dataset_hash": manifest["dataset_hash"]},
               "adabn": adabn, "windows": int(len(x)),
               **per_recording(np.asarray(labels["sim_id"]), recording, truth, pred, names)}
    known = truth >= 0
    if known.any():  # scored where the labels hold one of the model's classes
        summary["windows_scored"] = int(known.sum())
        summary["balanced_accuracy"] = balanced_accuracy(truth[known], pred[known])
    return cols, summary

