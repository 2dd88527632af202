"""Trained models that travel: saved beside their results, loaded without executing code, and
applied to any dataset whose recording they were trained on.

A saved model is a folder ``<results>.model/`` holding ``model.json`` (what it is, what it
was trained on: task, classes, sample rate, window, channels, normalisation, the frequency
columns it reads; the id of the run that wrote it; the library versions) and its fitted
state: ``weights.pt`` (a torch state dict, loaded with ``weights_only=True``) for the torch
models, ``estimator.skops`` (scikit-learn's own objects in skops' format, which loads without
running pickled code) for the rest.

A model folder is someone else's file until checked, and nothing in it can run code:
``load_model`` accepts from a skops file only the types skops trusts by itself (scikit-learn's
estimators, numpy's and scipy's ufuncs, plain containers) and the exact names of
``ALLOWED_TYPES``, the few more that the project's own models hold, and refuses any other by
name; a torch model's ``model.json`` may name only a registered network
(``training.MODULES``); a network of the user's own is named by the user
(``load_model(..., module=...)``, ``brsbench-predict ... module=``), never imported because
the file says so. Every field read from ``model.json`` is checked; a bad one is refused in
one line naming the file, the field and the fix; and the description with its state file must
match the digest the saver wrote over both (``description_digest``; a folder without one is
refused), so an edited normalisation, sample rate, window or channel list, each valid alone,
is refused too.
"""

from __future__ import annotations

import hashlib
import json
import os
import uuid
from typing import Any

import numpy as np

from brsbench.errors import UserError, invalid, is_number
from brsbench.files import atomic_path, json_text, write_json_atomic

from .data import NORMALIZE, check_compatible, content_hash, inputs, load
from .record import ResultRecord
from .tasks import DIAGNOSE_CLASSES, TASKS

FORMAT = "brsbench-model"
#: The exact names, beyond skops' own trusted set, of the types a saved brsbench model may
#: hold: the union of ``skops.io.get_untrusted_types`` over the dumps of every shipped
#: non-torch model (conf/model/*.yaml), each fitted by ``benchmark.run(..., save_model=True)``
#: on the tiny dataset for both tasks (one that adapts, on a small rig's set against a 'real'
#: import, split=sim2real) (tests/models/test_persist.py re-derives it and fails
#: when a model needs a name missing here). No function, method or callable of builtins,
#: collections or operator is or may be on it: skops reports a function by its name
#: (``builtins.exec``) and a bound method as ``<type>.<method>``, so an exact list refuses
#: them, where a module prefix let them through.
ALLOWED_TYPES = (
    "brsbench.models.classical.EnvelopeRule",
    "brsbench.models.coral.CoralLines",
    "brsbench.models.features.BandEnergies",
    "brsbench.models.features.EnvelopeAmplitudes",
    "brsbench.models.features.TimeStats",
    "sklearn.calibration._CalibratedClassifier",
    "sklearn.calibration._SigmoidCalibration",
    "sklearn.ensemble._hist_gradient_boosting.predictor.TreePredictor",
    "sklearn.tree._tree.Tree",
)
#: what re-saving takes, said in every refusal of a damaged or edited model folder
RESAVE = "re-save the model with brsbench-bench ... save_model=true"
DETECT_CLASSES = ["healthy", "defective"]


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


#: the fitted state's file of each kind of model
STATE_FILE = {"torch": "weights.pt", "sklearn": "estimator.skops"}


def _file_sha256(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def description_digest(desc: dict, state_sha256: str) -> str:
    """The sha256 of a model's description (every field of ``model.json`` but ``digest``) and
    of its fitted state's file: what the saver wrote, which ``load_model`` recomputes, so
    that an edited field (the normalisation, the sample rate, the window, the channels) or a
    swapped state file is refused rather than applied."""
    body = {k: v for k, v in desc.items() if k != "digest"}
    blob = json.dumps(body, sort_keys=True) + "\n" + state_sha256
    return hashlib.sha256(blob.encode()).hexdigest()


def save_model(estimator: Any, model_dir: str, info: dict) -> str:
    """Write a fitted estimator and its description (``info``: task, class names, sample
    rate, window, channels, normalisation, frequency columns; ``run_id``, the id its results
    record holds, a fresh one when not given) to ``model_dir``."""
    from .training import TorchClassifier

    os.makedirs(model_dir, exist_ok=True)
    desc = {"format": FORMAT, "run_id": uuid.uuid4().hex, **info, "versions": versions()}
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
    desc = json.loads(json_text(desc))  # as it will be read back
    desc["digest"] = description_digest(
        desc, _file_sha256(os.path.join(model_dir, STATE_FILE[desc["kind"]])))
    write_json_atomic(os.path.join(model_dir, "model.json"), desc)  # last: marks it complete
    return model_dir


def _read_json(path: str, what: str) -> dict:
    """A JSON object from ``path``, or a one-line refusal naming it."""
    try:
        with open(path) as fh:
            out = json.load(fh)
    except UnicodeDecodeError as err:
        raise UserError(f"{path} is not a {what} (not text: {err.reason}); {RESAVE}") from None
    except json.JSONDecodeError as err:
        raise UserError(f"{path} is not a {what} (not JSON: {err.msg} at line {err.lineno}); "
                        f"{RESAVE}") from None
    if not isinstance(out, dict):
        raise UserError(f"{path} is not a {what} (a JSON {type(out).__name__}, not an "
                        f"object); {RESAVE}")
    return out


def _strings(value: Any, empty: bool = False) -> bool:
    return (isinstance(value, list) and (empty or len(value) > 0)
            and all(isinstance(v, str) for v in value))


def field(file: str, key: str, value: Any, ok: bool, expected: str) -> None:
    """Refuse a bad field of a model description: its file, key and value, and the fix."""
    if not ok:
        raise invalid(f"{file}: {key}", value, expected,
                      f"the file was damaged or edited; {RESAVE}")


def load_model(path: str, module: Any = None) -> tuple[Any, dict]:
    """``(estimator, description)`` of a saved model (its folder, or its results JSON, whose
    run must be the one that wrote the folder). ``module``: the network of a torch model
    trained on a module of the user's own (an import path ``pkg.mod:Name`` or the callable),
    which the folder may name but is never imported for."""
    model_dir = model_dir_of(path)
    meta_path = os.path.join(model_dir, "model.json")
    if path.endswith(".json") and not os.path.isfile(path):
        raise FileNotFoundError(f"{path}: no such results file; give a results JSON of a run "
                                "made with brsbench-bench ... save_model=true, or its .model "
                                "folder")
    if not os.path.isfile(meta_path):
        raise FileNotFoundError(f"{meta_path}: no saved model; train it with "
                                "brsbench-bench ... save_model=true")
    desc = _read_json(meta_path, "brsbench model description")
    field(meta_path, "format", desc.get("format"), desc.get("format") == FORMAT, repr(FORMAT))
    field(meta_path, "run_id", desc.get("run_id"),
          desc.get("run_id") is None or isinstance(desc["run_id"], str), "a string")
    if path.endswith(".json"):
        _check_run(path, model_dir, desc)
    kind = desc.get("kind")
    field(meta_path, "kind", kind, kind in ("torch", "sklearn"), "'torch' or 'sklearn'")
    _check_digest(model_dir, meta_path, desc)
    if kind == "torch":
        return _load_torch(model_dir, meta_path, desc, module), desc
    if module is not None:
        raise UserError(f"module={module!r} names the network of a torch model, and "
                        f"{model_dir} holds a scikit-learn model; leave module out")
    return _load_skops(os.path.join(model_dir, "estimator.skops"), meta_path, desc), desc


def _check_digest(model_dir: str, meta_path: str, desc: dict) -> None:
    """The description and the state file must be what the saver wrote together
    (``description_digest``); a folder without a digest (saved before models carried one, or
    stripped of it) is refused with the fix, since nothing would then tie its fields to its
    state. A digest is not a signature: whoever rewrites a whole folder can recompute it,
    which is why nothing in a folder can run code and every field is checked behind it."""
    digest = desc.get("digest")
    if "digest" not in desc:
        raise UserError(f"{meta_path} has no digest: it was saved before models carried one "
                        "(or the digest was removed), so its description cannot be tied to "
                        f"its state file; {RESAVE}")
    field(meta_path, "digest", digest,
          isinstance(digest, str) and len(digest) == 64, "a sha256 (64 hex digits)")
    state = os.path.join(model_dir, STATE_FILE[desc["kind"]])
    if not os.path.isfile(state):
        raise FileNotFoundError(f"{state}: missing beside {meta_path}; {RESAVE}")
    if description_digest(desc, _file_sha256(state)) != digest:
        raise UserError(f"{meta_path} and {state} are not what was saved "
                        "together (their digest does not match: a field of the description "
                        "was edited, or the state file replaced or damaged); the model is not "
                        f"applied, as it would read the windows another way; {RESAVE}")


def _check_run(path: str, model_dir: str, desc: dict) -> None:
    """A results JSON and the model folder beside it must be of one run: a run made without
    ``save_model`` leaves an older run's folder in place, which is not this record's model."""
    record = ResultRecord.read(path)
    if record.model_id is None:
        raise UserError(f"{path} records no saved model of its run (it was made without "
                        f"save_model=true, or before models carried their run's id), so "
                        f"{model_dir} is not its model; rerun it with brsbench-bench ... "
                        "save_model=true, or pass model=<the .model folder> to apply that "
                        "folder's model as it is")
    if record.model_id != desc.get("run_id"):
        raise UserError(f"{model_dir} was written by another run than {path} (run id "
                        f"{desc.get('run_id')!r}, the record's {record.model_id!r}); "
                        "rerun it with brsbench-bench ... save_model=true, or pass "
                        f"model={model_dir} to apply that folder's model as it is")


def _load_torch(model_dir: str, meta_path: str, desc: dict, module: Any):
    import pickle

    import torch

    from .training import TorchClassifier

    file = os.path.join(model_dir, "weights.pt")
    if not os.path.isfile(file):
        raise FileNotFoundError(f"{file}: missing beside {meta_path}; {RESAVE}")
    try:
        weights = torch.load(file, weights_only=True, map_location="cpu")
    except (pickle.UnpicklingError, RuntimeError, EOFError, ValueError, TypeError,
            AttributeError, KeyError, OSError) as err:
        # a damaged or crafted file: weights_only refuses what is not plain tensors, and any
        # of these is the file's fault, not a bug here
        msg = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise UserError(f"{file} is not a readable torch state dict ({msg[:200]}); "
                        f"{RESAVE}") from None
    if not (isinstance(weights, dict) and weights
            and all(isinstance(k, str) and isinstance(v, torch.Tensor)
                    for k, v in weights.items())):
        raise UserError(f"{file} is not a torch state dict (a {type(weights).__name__}, not "
                        f"a mapping of names to tensors); {RESAVE}")
    state = desc.get("torch")
    field(meta_path, "torch", type(state).__name__, isinstance(state, dict),
          "the model's description (an object)")
    return TorchClassifier.from_state(state, weights, module=module, source=meta_path,
                                      weights_source=file)


def _load_skops(file: str, meta_path: str, desc: dict):
    import skops.io as sio

    if not os.path.isfile(file):
        raise FileNotFoundError(f"{file}: missing beside {meta_path}; {RESAVE}")
    try:
        untrusted = sio.get_untrusted_types(file=file)
    except Exception as err:  # noqa: BLE001 - a damaged or crafted zip fails in any way
        raise UserError(f"{file} is not a readable skops file ({type(err).__name__}: "
                        f"{str(err)[:200]}); {RESAVE}") from None
    refused = [t for t in untrusted if t not in ALLOWED_TYPES]
    if refused:
        raise UserError(f"{file} holds types no brsbench model holds, refused: {refused}; "
                        "a saved model may hold scikit-learn's estimators and "
                        f"{list(ALLOWED_TYPES)} (load it with skops.io.load yourself only "
                        "if you trust who made it)")
    try:
        est = sio.load(file, trusted=untrusted)
    except Exception as err:  # noqa: BLE001 - as above: only allowed types are built
        raise UserError(f"{file} is not a readable skops file ({type(err).__name__}: "
                        f"{str(err)[:200]}); {RESAVE}") from None
    check_trees(est, file)
    classes = getattr(est, "classes_", None)
    if classes is None or not callable(getattr(est, "predict_proba", None)):
        raise UserError(f"{file} holds a {type(est).__name__}, not a fitted classifier; "
                        f"{RESAVE}")
    field(meta_path, "classes", desc.get("classes"),
          desc.get("classes") == np.asarray(classes).tolist(),
          f"the estimator's classes {np.asarray(classes).tolist()}")
    return est


def _objects(obj: Any, seen: set | None = None):
    """Every object reachable from a loaded estimator through its attributes and containers."""
    seen = set() if seen is None else seen
    if id(obj) in seen or isinstance(obj, (str, bytes, int, float, bool, type(None))):
        return
    seen.add(id(obj))
    yield obj
    if isinstance(obj, dict):
        children = list(obj.values())
    elif isinstance(obj, (list, tuple, set)):
        children = list(obj)
    elif isinstance(obj, np.ndarray):
        children = list(obj.ravel()) if obj.dtype == object else []
    else:
        children = list(getattr(obj, "__dict__", {}).values())
    for child in children:
        yield from _objects(child, seen)


def check_trees(est: Any, file: str) -> None:
    """The trees of a loaded estimator are trees: scikit-learn's prediction code follows
    each node's child indices and reads its feature without bounds checks, so a crafted
    file could make it read outside its arrays or loop forever. Every split node's children
    must lie after it (as scikit-learn builds them, which also rules out a cycle) and inside
    the tree, and its feature inside the inputs; a categorical split (no brsbench model
    makes one) is refused."""
    from sklearn.ensemble._hist_gradient_boosting.predictor import TreePredictor
    from sklearn.tree._tree import Tree

    def bad(what: str) -> UserError:
        return UserError(f"{file} holds a malformed tree ({what}): it was not written by "
                         f"brsbench's save_model, or is damaged; {RESAVE}")

    checked: set[int] = set()
    for obj in _objects(est):
        if isinstance(getattr(obj, "tree_", None), Tree):  # a decision tree, on its own or
            _check_tree(obj.tree_, getattr(obj, "n_features_in_", None), bad)  # in a forest
            checked.add(id(obj.tree_))
        elif isinstance(obj, Tree):  # (a model's own are met after the model)
            if id(obj) not in checked:
                raise bad("a tree outside a decision-tree model")
        elif isinstance(obj, TreePredictor):  # (a model's own are met after the model)
            if id(obj) not in checked:
                raise bad("a histogram tree outside a gradient-boosting model")
        if hasattr(obj, "estimators_") and hasattr(obj, "n_features_in_"):
            # an ensemble checks its input's width and hands it to its trees unchecked
            for sub in _flat(obj.estimators_):
                if hasattr(sub, "tree_") and getattr(sub, "n_features_in_", None) \
                        != obj.n_features_in_:
                    raise bad(f"a tree of {getattr(sub, 'n_features_in_', None)!r} features in "
                              f"an ensemble of {obj.n_features_in_!r}")
        if hasattr(obj, "_predictors"):  # HistGradientBoosting*: trees over its inputs
            n_features = getattr(obj, "n_features_in_", None)
            if not (is_number(n_features) and n_features >= 1):
                raise bad(f"a gradient-boosting model of {n_features!r} features")
            for pred in (p for stage in obj._predictors for p in stage):
                if not isinstance(pred, TreePredictor):
                    raise bad(f"a {type(pred).__name__} among the trees")
                _check_hist_tree(pred.nodes, n_features, bad)
                checked.add(id(pred))


def _flat(items: Any):
    """The estimators of a list, a list of lists or an object array (an ensemble's
    ``estimators_``), one by one, never iterating into an estimator itself."""
    if isinstance(items, (list, tuple)):
        for item in items:
            yield from _flat(item)
    elif isinstance(items, np.ndarray) and items.dtype == object:
        yield from items.ravel().tolist()
    else:
        yield items


def _check_tree(tree: Any, n_features: Any, bad) -> None:
    """One decision tree (``check_trees``): scikit-learn checks a model's input against the
    model's ``n_features_in_`` only, so the tree must split on features below that."""
    if not (is_number(n_features) and n_features >= 1 and tree.n_features == n_features):
        raise bad(f"a tree over {tree.n_features} features in a model of {n_features}")
    n = int(tree.node_count)
    left, right = np.asarray(tree.children_left), np.asarray(tree.children_right)
    feat = np.asarray(tree.feature)
    split = np.flatnonzero(left != -1)
    idx = np.arange(n)
    if len(left) != n or ((left == -1) != (right == -1)).any():
        raise bad("a node with one child")
    if ((left[split] <= idx[split]) | (left[split] >= n) | (right[split] <= idx[split])
            | (right[split] >= n)).any():
        raise bad("a child index outside the tree or before its parent")
    if ((feat[split] < 0) | (feat[split] >= n_features)).any():
        raise bad("a split on a feature the model has not")


def _check_hist_tree(nodes: np.ndarray, n_features: int, bad) -> None:
    """One histogram tree of a gradient-boosting model (``check_trees``)."""
    n, idx = len(nodes), np.arange(len(nodes))
    split = ~nodes["is_leaf"].astype(bool)
    left, right = nodes["left"].astype(np.int64), nodes["right"].astype(np.int64)
    if ((left <= idx) | (left >= n) | (right <= idx) | (right >= n))[split].any():
        raise bad("a child index outside the tree or before its parent")
    feat = nodes["feature_idx"].astype(np.int64)[split]
    if ((feat < 0) | (feat >= n_features)).any():
        raise bad("a split on a feature the model has not")
    if nodes["is_categorical"].astype(bool)[split].any():
        raise bad("a categorical split, which no brsbench model makes")


def check_description(desc: dict, est: Any, meta_path: str) -> None:
    """Every field of ``model.json`` that applying the model reads: its task, class names
    (those of the task, covering the estimator's classes), sample rate, window, channels,
    normalisation and frequency columns."""
    from brsbench.datasets.schema import class_names

    from .classical import needs_frequencies

    field(meta_path, "model", desc.get("model"), isinstance(desc.get("model"), str),
          "the model's name (a string)")
    task = desc.get("task")
    field(meta_path, "task", task, task in TASKS, f"one of {list(TASKS)}")
    field(meta_path, "normalize", desc.get("normalize"), desc.get("normalize") in NORMALIZE,
          f"one of {list(NORMALIZE)}")
    names = desc.get("class_names")
    sizes = desc.get("class_sizes_mm")
    fixed = {"detect": DETECT_CLASSES, "diagnose": DIAGNOSE_CLASSES}
    if task in fixed:
        field(meta_path, "class_names", names, names == fixed[task],
              f"{fixed[task]} (the {task} task's classes)")
        field(meta_path, "class_sizes_mm", sizes, sizes is None, f"null for task {task!r}")
    else:
        field(meta_path, "class_sizes_mm", sizes,
              isinstance(sizes, list) and len(sizes) > 0
              and all(is_number(s) and s >= 0 for s in sizes)
              and sizes == sorted(set(sizes)),
              "the size classes in mm (ascending numbers >= 0)")
        field(meta_path, "class_names", names, names == class_names(sizes),
              f"{class_names(sizes)} (the names of class_sizes_mm)")
    classes = np.asarray(est.classes_)
    field(meta_path, "class_names", names,
          classes.dtype.kind in "iu" and len(np.unique(classes)) == len(classes)
          and classes.min(initial=0) >= 0 and classes.max(initial=-1) < len(names),
          f"a name for each of the estimator's classes {classes.tolist()}")
    rate = desc.get("sample_rate_hz")
    field(meta_path, "sample_rate_hz", rate, is_number(rate) and rate > 0,
          "a positive number (Hz)")
    window = desc.get("window")
    field(meta_path, "window", window,
          isinstance(window, int) and not isinstance(window, bool) and window > 0,
          "a positive whole number of samples")
    field(meta_path, "channels", desc.get("channels"), _strings(desc.get("channels"))
          and len(set(desc["channels"])) == len(desc["channels"]),
          "a list of distinct channel names")
    cols = desc.get("frequency_columns")
    want = [] if getattr(est, "net_", None) is not None else list(needs_frequencies(est))
    field(meta_path, "frequency_columns", cols, cols == want,
          f"{want} (the label columns the estimator's envelope lines read)")
    bg = (desc.get("trained_on") or {}).get("background")
    if bg is not None:
        recs = bg.get("recordings") if isinstance(bg, dict) else None
        field(meta_path, "trained_on.background", bg,
              isinstance(bg, dict) and isinstance(bg.get("content_hash"), str)
              and isinstance(recs, list) and all(
                  isinstance(r, dict) and isinstance(r.get("recording"), int)
                  and (r.get("sha256") is None or isinstance(r["sha256"], str))
                  and isinstance(r.get("history_windows"), list)
                  and all(isinstance(i, int) for i in r["history_windows"]) for r in recs),
              "the real windows the model trained on: a content hash and, per recording, "
              "its number, its file's sha256 and window indices")
    _check_adapted_to(desc, est, meta_path)


TARGET_PARTS = ("test", "first_half", "dir")


def _adapts(est: Any) -> bool:
    """Whether the estimator adapts to a target's windows: its ``brsbench_inputs`` hold
    ``target_windows`` (as ``benchmark.declared_inputs`` reads them; read here directly, the
    bench importing this module)."""
    return "target_windows" in frozenset(getattr(est, "brsbench_inputs", frozenset()))


def adaptation_of(estimator: Any) -> str:
    """The name of what an adapting model does with its target's windows (``adapted_to``'s
    ``adaptation``): a torch model's ``adaptation`` (``adabn``, ``dann``, ``coral``,
    ``self_training``), ``coral_lines`` for the envelope lines aligned by CORAL
    (:class:`brsbench.models.coral.CoralLines`), else the estimator's class name."""
    from .coral import CoralLines

    method = getattr(estimator, "_method", None)
    if callable(method):
        return method()
    return "coral_lines" if isinstance(estimator, CoralLines) else type(estimator).__name__


def _check_adapted_to(desc: dict, est: Any, meta_path: str) -> None:
    """``adapted_to``, the real import whose unlabelled windows an adapting model was fitted
    to (``benchmark._save``), where it is given: only for a model that adapts, each of its
    fields of its type. An adapting model without it (saved before the field existed) is
    ``check_target``'s to answer."""
    got = desc.get("adapted_to")
    if got is None:
        return
    if not _adapts(est):
        field(meta_path, "adapted_to", got, False, "absent for a model that adapts to no "
              "target (its estimator reads no target windows)")
    field(meta_path, "adapted_to", got, isinstance(got, dict),
          "a mapping naming the import the model was adapted to (its name, hashes, path, "
          "part, windows, adaptation)")
    part = got.get("part")
    rows = got.get("rows")
    for key, ok, what in (
            ("name", isinstance(got.get("name"), str), "a dataset name"),
            ("dataset_hash", isinstance(got.get("dataset_hash"), str), "a hash (text)"),
            ("content_hash", isinstance(got.get("content_hash"), str), "a hash (text)"),
            ("path", isinstance(got.get("path"), str), "a path (text)"),
            ("test_content_hash", isinstance(got.get("test_content_hash"), str),
             "the content hash (text) of the import the run scored"),
            ("test_path", isinstance(got.get("test_path"), str), "a path (text)"),
            ("part", part in TARGET_PARTS, f"one of {list(TARGET_PARTS)}"),
            ("windows", isinstance(got.get("windows"), int)
             and not isinstance(got.get("windows"), bool) and got["windows"] >= 2,
             "a whole number >= 2"),
            ("adaptation", isinstance(got.get("adaptation"), str) and got["adaptation"] != "",
             "the adaptation's name (text)"),
            ("rows", (rows is None) if part != "first_half" else (
                isinstance(rows, list) and len(rows) == got.get("windows")
                and all(isinstance(r, int) and not isinstance(r, bool) and r >= 0
                        for r in rows) and rows == sorted(set(rows))),
             "the import's rows the model was adapted to, ascending whole numbers, one per "
             "window, with part first_half (absent otherwise)")):
        field(meta_path, f"adapted_to.{key}", got.get(key), ok, what)


def check_target(desc: dict, est: Any, data_dir: str, manifest: dict, n_rows: int,
                 adabn: bool, other_target: bool) -> tuple[dict | None, np.ndarray]:
    """An adapting model's target against the windows it is applied to: ``(what the summary
    says of it, or None for a model that adapts to nothing; the rows of these windows that it
    was adapted to and that its run did not score, left out of the votes and scores)``.

    An aligned model read on another machine's windows reads them through the first
    machine's moments, a silent error: windows of an import other than the one it was adapted
    to and the one its run scored (by content hash) are refused unless the user says so
    (``other_target``), or a model adapted by AdaBN alone is adapted to them again
    (``adabn``, its whole adaptation); ``adabn`` on a model adapted otherwise is refused (it
    would re-estimate a DANN's batch norm behind its alignment). With ``split.target_part=
    first_half``, the windows adapted to are those of the first half of each recording: on
    that import they are marked and left out of the score, as the run left them out."""
    target = desc.get("adapted_to")
    none = np.zeros(n_rows, dtype=bool)
    adaptation = (target or {}).get("adaptation") or adaptation_of(est)
    if adabn and _adapts(est) and adaptation != "adabn":
        raise invalid("adabn", True, f"false for a model adapted by {adaptation}",
                      f"{desc['model']}'s adaptation is not its batch-norm statistics alone, "
                      "which adabn=true would re-estimate behind it: leave adabn out")
    readapted = bool(adabn and adaptation == "adabn")
    if target is None and _adapts(est):  # saved before models named their target
        if not (other_target or readapted):
            raise UserError(f"{desc['model']} adapts to a target's windows, and its "
                            "model.json names no import it was adapted to (saved before "
                            f"brsbench recorded it): {RESAVE} to have it named, or pass "
                            "other_target=true to apply it as it was adapted"
                            + (", or adabn=true to adapt it to these windows"
                               if adaptation == "adabn" else ""))
        return {"adaptation": adaptation, "named": False, "readapted_by_adabn": readapted,
                "same_import": None, "run_test_import": None}, none
    if target is None:
        if other_target:
            raise invalid("other_target", True, "false for a model that adapts to nothing",
                          f"{desc['model']} was fitted to no target's windows: leave "
                          "other_target out")
        return None, none
    here = content_hash(manifest)
    same, scored = here == target["content_hash"], here == target["test_content_hash"]
    if not (same or scored or readapted or other_target):
        fix = ("pass adabn=true to re-estimate its batch-norm statistics on these windows "
               "(its whole adaptation), or " if adaptation == "adabn" else "")
        raise invalid("data_dir", data_dir,
                      f"the import the model was adapted to, {target['name']!r} (content "
                      f"hash {target['content_hash']}, {target['path']})"
                      + ("" if target["test_content_hash"] == target["content_hash"] else
                         f", or the one its run scored ({target['test_content_hash']}, "
                         f"{target['test_path']})"),
                      f"{desc['model']} was aligned ({adaptation}) to that import's "
                      "unlabelled windows and reads another's through the first one's "
                      f"statistics: {fix}train it again adapted to these windows "
                      "(brsbench-bench ... save_model=true split.target_part=dir "
                      f"split.target_dir={data_dir}; no label of them is read), or pass "
                      "other_target=true to apply it as it was adapted")
    adapted = none.copy()
    if same and target["part"] == "first_half":
        rows = np.asarray(target["rows"], dtype=np.int64)
        if rows.size and rows.max() >= n_rows:
            raise UserError(f"{desc['model']}'s model.json: adapted_to.rows reach row "
                            f"{int(rows.max())} of an import of {n_rows} rows whose content "
                            f"hash is the one named; the file was edited: {RESAVE}")
        adapted[rows] = True
    info = {k: v for k, v in target.items() if k != "rows"}
    return {**info, "named": True, "same_import": bool(same), "run_test_import": bool(scored),
            "readapted_by_adabn": readapted}, adapted


def training_background(desc: dict, labels: dict, manifest: dict) -> tuple[np.ndarray, list]:
    """The windows of a dataset (its labels, its manifest) that the model trained on, as its
    training set's real healthy background (``background_dir``): in the background's own
    import or any other import of the same files at the model's rate and window, the windows
    of the same source file (by sha256, whichever variable of it a recording reads: the same
    stretch of time) at the same window index; and those files' names."""
    bg = (desc.get("trained_on") or {}).get("background")
    n = len(np.asarray(labels["sim_id"]))
    mask = np.zeros(n, dtype=bool)
    if bg is None or "recording" not in labels:
        return mask, []
    windows: dict[str, set] = {}
    for r in bg["recordings"]:
        if r.get("sha256") is not None:
            windows.setdefault(r["sha256"], set()).update(r["history_windows"])
    sources = manifest.get("sources")
    sources = [s for s in (sources if isinstance(sources, list) else [])
               if isinstance(s, dict) and isinstance(s.get("recording"), int)
               and s.get("sha256") in windows]
    rec = np.asarray(labels["recording"]).astype(np.int64)
    win = np.asarray(labels["window_index"]).astype(np.int64)
    for s in sources:
        mask |= (rec == s["recording"]) & np.isin(win, sorted(windows[s["sha256"]]))
    return mask, (sorted({str(s.get("file")) for s in sources}) if mask.any() else [])


def _history_threshold(full, names, data_dir, labels, manifest, recordings, fraction):
    """The history's window mask, every window's class under the history threshold, and
    what the summary says of it (``predict_dataset``)."""
    from . import history as H
    from .sim2real import apply_offsets, history_offsets

    bg = H.named_history(data_dir, recordings, fraction, labels, manifest, names, prefix="")
    mask = H.history_mask(bg, labels)
    healthy = list(names).index("healthy")
    b = history_offsets(full[mask], healthy, H.PERCENTILE)
    pred_h = np.argmax(apply_offsets(full, b), axis=1)
    info = {"history_recordings": [r["recording"] for r in bg["recordings"]],
            "fraction": bg["fraction"], "history_windows": int(mask.sum()),
            "percentile": H.PERCENTILE, "offsets": [float(v) for v in b],
            "history_called_healthy": float(np.mean(pred_h[mask] == healthy))}
    return mask, pred_h, info


def predict_dataset(path: str, data_dir: str, adabn: bool = False,
                    module: Any = None, history_recordings: Any = None,
                    history_fraction: float | None = None,
                    other_target: bool = False) -> tuple[dict, dict]:
    """Apply a saved model to every window of ``data_dir``: ``(columns, summary)``.

    ``columns``: per window its keys (``sim_id``, ``window_index``, ``recording`` where the
    dataset has it), its labels, one probability column per class (``p_<class>``) and the
    predicted class. ``summary``: per recording (``sim_id``) the share of its windows given to
    each class and the majority vote, and where the labels hold the model's classes, the
    windows' balanced accuracy. ``adabn``: re-estimate a torch model's batch-norm statistics
    on these windows first. ``module``: the user's own network (``load_model``).

    ``history_recordings``: recordings of ``data_dir`` the user knows were healthy; the first
    ``history_fraction`` (0.5) of each is the machine's healthy history, and the model's
    healthy decision is set on it as the board's history threshold sets it
    (``brsbench.models.sim2real.history_offsets``: at the 99th percentile of the history's
    fault scores, every window but the highest called healthy below 100 of them): the
    column ``predicted_history`` holds each window's class under that threshold, ``history``
    whether the window is one of the history's, and the summary's ``history`` the offsets, the
    votes and score under it over the windows that are not history, and
    ``auroc_against_target``, the AUROC of the history against every other window the model
    did not train on (those it was adapted to among them), read with no label of theirs
    (``brsbench.models.sim2real.history_auroc``; None where no window is left). The history's
    windows are left out of the votes and the score as the model stands too, as the board
    drops them from its test set (``history_windows_left_out``); ``classes_scored`` says how
    many classes the scored windows' labels hold (on one, the score is the share called it).

    A model trained on this dataset's own healthy windows (``background_dir``), or on another
    import of the same files, predicts them too, marks them (column ``training_background``)
    and leaves them out of every vote and score (``training_background_windows`` and
    ``training_background_files`` in the summary); such a model takes no
    ``history_recordings``, its training set standing on a history already."""
    from brsbench.datasets.schema import defect_locations

    from .sim2real import per_recording
    from .tasks import balanced_accuracy, class_of

    est, desc = load_model(path, module=module)
    check_description(desc, est, os.path.join(model_dir_of(path), "model.json"))
    _, labels, meta, manifest = load(data_dir)
    check_compatible(desc, meta, data_dir)
    target, adapted = check_target(desc, est, data_dir, manifest, len(labels["sim_id"]),
                                   adabn, other_target)
    needed = list(desc["frequency_columns"]) + (
        ["fs_hz"] if getattr(est, "speed_input", False) else [])
    absent = [c for c in needed if c not in labels]
    if absent:
        raise UserError(f"{data_dir} has no label columns {absent}, which the model reads; "
                        "import the data with each recording's rpm and bearing")
    x = inputs(data_dir, desc["normalize"])
    x = x[:, [list(meta["channels"]).index(c) for c in desc["channels"]]]
    kw = ({"freqs": np.stack([labels[c] for c in desc["frequency_columns"]], 1)}
          if desc["frequency_columns"] else {})
    if getattr(est, "speed_input", False):
        kw["speed"] = np.asarray(labels["fs_hz"])
    if adabn:
        if not hasattr(est, "adapt"):
            raise UserError(f"adabn=true needs a torch model; {desc['model']} has no "
                            "batch-norm statistics to re-estimate")
        est.adapt(x, **({"speed": kw["speed"]} if "speed" in kw else {}))
    import sklearn

    with sklearn.config_context(enable_metadata_routing=True):
        proba = est.predict_proba(x, **kw)
    names = desc["class_names"]
    full = np.zeros((len(x), len(names)))
    full[:, np.asarray(est.classes_)] = proba
    pred = full.argmax(axis=1)
    hist = None
    if history_recordings is not None and (desc.get("trained_on") or {}).get("background"):
        raise invalid("history_recordings", history_recordings,
                      "unset for a model trained on a machine's healthy history",
                      "its training set stands on the history of "
                      f"{desc['trained_on']['name']!r} (background_dir) already; leave "
                      "history_recordings out, as the bench's split.history_recordings is")
    if history_recordings is not None:
        hist = _history_threshold(full, names, data_dir, labels, manifest, history_recordings,
                                  history_fraction)
    elif history_fraction is not None:
        raise invalid("history_fraction", history_fraction, "set only with history_recordings",
                      "name the healthy recordings it takes a share of "
                      "('history_recordings=[97]'), or leave it out")
    cols = {k: np.asarray(labels[k]) for k in ("sim_id", "window_index", "recording",
                                                "condition", "defect", "defect_mm")
            if k in labels}
    if desc["task"] == "diagnose":  # the truth the classes name, with the column or without
        cols["defect_location"] = defect_locations(labels).astype(object)
    cols.update({f"p_{n}": full[:, i] for i, n in enumerate(names)})
    cols["predicted"] = np.asarray(names, dtype=object)[pred]
    recording = np.asarray(labels.get("recording", labels["sim_id"]))
    truth = class_of(desc["task"], labels, desc.get("class_sizes_mm"))
    # the windows the model trained on (its training set's real background): predicted,
    # marked, and left out of every vote and score
    trained, files = training_background(desc, labels, manifest)
    if trained.any():
        cols["training_background"] = trained
    # and those it was adapted to where its run scored the others (split.target_part=
    # first_half), left out as the run left them out
    if adapted.any():
        cols["adapted_window"] = adapted
    scored = ~trained & ~adapted
    if hist is not None:
        mask, pred_h, info = hist
        cols["history"] = mask
        cols["predicted_history"] = np.asarray(names, dtype=object)[pred_h]
        # the history's windows set the alarm and are scored by nothing, as the board drops
        # them from its test set: every vote and score below reads the other windows
        scored &= ~mask
        rest = scored
        # the history against every other window no training read (those a model was
        # adapted to among them, as on the board, which reads its import less the history),
        # their labels unread: how well this model tells this machine's faults, if those
        # windows hold any, from its healthy running
        from .sim2real import history_auroc

        auc = history_auroc(full[mask], full[~mask & ~trained], list(names).index("healthy"))
        info["auroc_against_target"] = auc if np.isfinite(auc) else None
        info.update(per_recording(np.asarray(labels["sim_id"])[rest], recording[rest],
                                  truth[rest], pred_h[rest], names))
        known_h = rest & (truth >= 0)
        if known_h.any():
            info["windows_scored"] = int(known_h.sum())
            info["classes_scored"] = int(np.unique(truth[known_h]).size)
            info["balanced_accuracy"] = balanced_accuracy(truth[known_h], pred_h[known_h])
    summary = {"model": desc["model"], "task": desc["task"], "data_dir": data_dir,
               "dataset": {"name": manifest["name"], "dataset_hash": manifest["dataset_hash"]},
               "adabn": adabn, "windows": int(len(x)),
               **({"adapted_to": target} if target is not None else {}),
               **per_recording(np.asarray(labels["sim_id"])[scored], recording[scored],
                               truth[scored], pred[scored], names)}
    if adapted.any():
        summary["adapted_windows_left_out"] = int(adapted.sum())
    if trained.any():
        summary["training_background_windows"] = int(trained.sum())
        summary["training_background_files"] = files
    if hist is not None:
        summary["history"] = hist[2]
        # the history's windows not already left out as trained on or adapted to (with a
        # first_half adapter the history's first half is both)
        summary["history_windows_left_out"] = int((hist[0] & ~trained & ~adapted).sum())
    known = (truth >= 0) & scored
    if known.any():  # scored where the labels hold one of the model's classes
        summary["windows_scored"] = int(known.sum())
        # on one class (a healthy recording, no labelled fault) balanced accuracy is the
        # share called that class: the print says so
        summary["classes_scored"] = int(np.unique(truth[known]).size)
        summary["balanced_accuracy"] = balanced_accuracy(truth[known], pred[known])
    if "recording" in labels:  # a real import's recordings (a simulation's lines are known)
        _envelopes(summary, x, labels, recording)
    return cols, summary


def _envelopes(summary: dict, x: np.ndarray, labels: dict, recording: np.ndarray) -> None:
    """Beside each recording's vote, the fault family its envelope carries and each family's
    height (``envelope``, ``envelope_db``; ``brsbench.analysis.signatures``, docs/model.md
    section 23: the bearing's lines, read by no model and no label), over all the
    recording's windows on the model's first channel (a gain, the recording's normalisation,
    moves no height); ``envelope_short`` where it has too few windows to say;
    ``envelope_unshared`` and ``envelope_unshared_db`` the same read on the lines no other
    family shares (``family_heights(unshared=True)``: where the two differ, the first rests
    on a line two families share). A recording whose
    lines cannot be read (no frequency columns, frequencies that change within it, a harmonic
    past the spectrum) has none, and the summary's ``envelope_note`` says why; so does a window
    too short to resolve the lines (bins over 2 Hz: most faults' lines then read as none)."""
    from brsbench.analysis.signatures import (label_frequencies, recording_signatures,
                                              window_note)

    notes, by = [], {}
    try:
        rates, freqs = label_frequencies(labels, "this dataset")
    except UserError as exc:
        summary["envelope_note"] = f"no envelope reading: {exc}"
        return
    for rec in dict.fromkeys(recording.tolist()):
        rows = np.flatnonzero(recording == rec)
        try:  # with the check beside it: the lines no other family shares (section 23)
            (row,) = recording_signatures(x[rows, 0, :], [rec] * len(rows), ["-"] * len(rows),
                                          rates[rows], {k: v[rows] for k, v in freqs.items()},
                                          with_unshared=True)
        except UserError as exc:
            notes.append(f"recording {rec}: {exc}")
            continue
        if "unshared_error" in row:
            notes.append(f"recording {rec}, on unshared lines: {row['unshared_error']}")
        by[rec] = row
    short = window_note(x.shape[-1], rates)
    if short:
        notes.append(short)
    if notes:
        summary["envelope_note"] = "; ".join(notes)
    for part in [summary] + ([summary["history"]] if "history" in summary else []):
        for r in part.get("recordings", []):
            e = by.get(r["recording"])
            if e is not None:
                r["envelope"], r["envelope_db"] = e["carries"], e["heights"]
                if "unshared" in e:
                    r["envelope_unshared"] = e["unshared"]["carries"]
                    r["envelope_unshared_db"] = e["unshared"]["heights"]
                if e["short"]:
                    r["envelope_short"] = True
