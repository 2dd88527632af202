"""Scoring predictions made elsewhere: the fixed test windows of a split, exported by their
keys, and a predictions file for them scored into the same results JSON as ``brsbench-bench``
writes (so it joins the board).

The test windows of a split depend on the dataset and the split's own seed only
(``split_seed``, 0 by default), never on a model's seed: ``test_keys`` lists them with the
dataset's content hash. ``score_predictions`` takes a table (CSV or Parquet) with the columns
``sim_id``, ``window_index``, ``snr_db``, ``content_hash`` and one ``p_<class>`` per class of
the task (``p_healthy``, ``p_defective``; or ``p_healthy``, ``p_0.15mm``...), checks that the
content hash is the dataset's and that the rows are exactly the test windows, each once, and
writes the results record.
"""

from __future__ import annotations

import os
from importlib import resources

import numpy as np
import yaml

import brsbench
from brsbench.errors import UserError

from .benchmark import check_model_name, machine, result_path, save_predictions, test_part
from .data import content_hash, dataset_info, load, rows_hash, window_keys
from .record import ResultRecord
from .tasks import BOOTSTRAP, targets, test_metrics


def split_kwargs(split: str) -> dict:
    """The keyword arguments of a split as its config in ``conf/split/`` gives them (what
    ``brsbench-bench split=<name>`` uses)."""
    import re

    if not isinstance(split, str) or not re.fullmatch(r"[a-z0-9_]+", split):
        raise UserError(f"--split must be the name of a split of conf/split/, got {split!r}; "
                        "e.g. --split iid")
    path = resources.files("brsbench.conf") / "split" / f"{split}.yaml"
    if not path.is_file():
        names = sorted(p.name[:-5] for p in (resources.files("brsbench.conf") / "split")
                       .iterdir() if p.name.endswith(".yaml"))
        raise UserError(f"split={split!r} is not a split of conf/split/; choose among {names}")
    conf = yaml.safe_load(path.read_text())
    conf.pop("name", None)
    if split == "sim2real":
        raise UserError("split=sim2real tests on another dataset: export that dataset's "
                        "windows with split=iid and fractions of your choosing, or score "
                        "with brsbench-bench")
    return conf


def _test_rows(data_dir: str, task: str, split: str, split_seed: int) -> np.ndarray:
    from brsbench.datasets.splits import make_split

    _, labels, meta, _ = load(data_dir)
    targets(task, labels, meta)  # refuses a task the dataset cannot pose
    sp = make_split(labels, split, split_seed, **split_kwargs(split))
    return test_part(sp, labels, task)


def test_keys(data_dir: str, task: str, split: str, split_seed: int = 0) -> tuple[dict, dict]:
    """``(columns, info)``: the keys of every test window (``sim_id``, ``window_index``,
    ``snr_db``, with the dataset's ``content_hash``) and what they are the test set of."""
    _, labels, meta, manifest = load(data_dir)
    rows = _test_rows(data_dir, task, split, split_seed)
    h = content_hash(manifest)
    cols = {"sim_id": np.asarray(labels["sim_id"])[rows],
            "window_index": np.asarray(labels["window_index"])[rows],
            "snr_db": np.asarray(labels["snr_db"], dtype=np.float64)[rows],
            "content_hash": np.full(len(rows), h, dtype=object)}
    _, class_names, _ = targets(task, labels, meta)
    info = {"dataset": manifest["name"], "content_hash": h, "task": task, "split": split,
            "split_seed": split_seed, "windows": int(len(rows)),
            "test_rows_hash": rows_hash(cols),
            "columns": ["sim_id", "window_index", "snr_db", "content_hash"]
            + [f"p_{n}" for n in class_names]}
    return cols, info


def read_table(path: str) -> dict:
    """A CSV or Parquet file as a mapping of column names to arrays."""
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    import pyarrow as pa

    if not os.path.isfile(path):
        raise FileNotFoundError(f"{path}: no such file")
    if not path.endswith((".parquet", ".csv")):
        raise UserError(f"{path}: give a .csv or .parquet file")
    try:
        t = pq.read_table(path) if path.endswith(".parquet") else pacsv.read_csv(path)
    except (pa.ArrowException, OSError) as err:
        raise UserError(f"{path} cannot be read as {'Parquet' if path.endswith('.parquet') else 'CSV'}"
                        f" ({' '.join(str(err).split())[:200]}); give the predictions "
                        "table") from None
    return {k: np.asarray(v) for k, v in t.to_pydict().items()}


#: how far a row's probabilities may sum from 1 (float32 rounding of a softmax is ~1e-7)
SUM_TOLERANCE = 1e-3


def check_probabilities(p: dict, class_names: list[str], where: str) -> np.ndarray:
    """The ``p_<class>`` columns as an ``(n, n_classes)`` array of probabilities: numbers,
    finite, in [0, 1], each row summing to 1 within ``SUM_TOLERANCE`` (never renormalised: a
    row that does not sum to 1 is not a distribution over these classes, and is refused with
    the rows named)."""
    cols = []
    for n in class_names:
        try:
            cols.append(np.asarray(p[f"p_{n}"], dtype=np.float64))
        except (TypeError, ValueError):
            raise UserError(f"{where}: column p_{n} is not numeric; give each class's "
                            "probability as a number") from None
    proba = np.stack(cols, axis=1) if cols else np.empty((0, 0))
    bad = ~np.isfinite(proba).all(axis=1) | (proba < 0).any(axis=1) | (proba > 1).any(axis=1)
    if bad.any():
        raise UserError(f"{where}: {int(bad.sum())} rows hold probabilities that are not finite "
                        f"numbers in [0, 1] (first at row {int(np.flatnonzero(bad)[0])}); give "
                        "each class's probability")
    total = proba.sum(axis=1)
    off = np.abs(total - 1.0) > SUM_TOLERANCE
    if off.any():
        i = int(np.flatnonzero(off)[0])
        raise UserError(f"{where}: {int(off.sum())} rows' probabilities do not sum to 1 (row {i} "
                        f"sums to {total[i]:.6g}, over {[f'p_{n}' for n in class_names]}); "
                        "give a distribution over the task's classes, e.g. a softmax")
    return proba


def score_predictions(predictions: str, data_dir: str, *, task: str, split: str, model: str,
                      results_dir: str, seed: int = 0, split_seed: int = 0) -> dict:
    """Check ``predictions`` against the fixed test windows and write the results record
    (``<results_dir>/<task>/<split>/<model>/seed<k>.json``)."""
    from brsbench.files import write_json_atomic

    check_model_name(model, "--model")
    _, labels, meta, manifest = load(data_dir)
    y, class_names, sizes = targets(task, labels, meta)
    rows = _test_rows(data_dir, task, split, split_seed)
    p = read_table(predictions)
    need = ["sim_id", "window_index", "snr_db", "content_hash"] + [f"p_{n}" for n in class_names]
    missing = [c for c in need if c not in p]
    if missing:
        raise UserError(f"{predictions}: columns {missing} are missing; the file needs {need} "
                        f"(brsbench-score keys {data_dir} --task {task} --split {split} lists "
                        "the windows and the content hash)")
    h = content_hash(manifest)
    hashes = set(map(str, p["content_hash"]))
    if hashes != {h}:
        raise UserError(f"{predictions}: made for dataset content {sorted(hashes)}, and "
                        f"{data_dir} holds {h}; predict on the windows of this dataset")
    keys = window_keys(labels)
    want = {keys[i] for i in rows}
    got = window_keys(p)
    if len(set(got)) != len(got):
        raise UserError(f"{predictions}: {len(got) - len(set(got))} windows appear twice; give "
                        "each test window once")
    extra, absent = set(got) - want, want - set(got)
    if extra or absent:
        raise UserError(f"{predictions}: {len(absent)} test windows are missing and "
                        f"{len(extra)} rows are not test windows of split={split} "
                        f"(split_seed={split_seed}); predict exactly the exported keys")
    index = {k: i for i, k in enumerate(keys)}
    order = np.array([index[k] for k in got])
    proba = check_probabilities(p, class_names, predictions)
    test_labels = {k: np.asarray(v)[order] for k, v in labels.items()}
    metrics, full = test_metrics(task, y[order], proba, np.arange(len(class_names)),
                                 len(class_names), sizes, test_labels)
    path = result_path(results_dir, task, split, model, seed)
    saved = save_predictions(path, test_labels, y[order], full, class_names)
    record = ResultRecord(
        model=model, task=task, split=split, seed=seed, metrics=metrics,
        class_names=class_names, n_test=int(len(order)), split_seed=split_seed,
        test_rows_hash=rows_hash(test_labels),
        n_test_simulations=int(len(np.unique(test_labels["sim_id"]))),
        bootstrap=dict(BOOTSTRAP), predictions=os.path.basename(saved),
        scored_from=os.path.abspath(predictions), dataset=dataset_info(data_dir),
        machine=machine(), brsbench_version=brsbench.__version__).to_dict()
    write_json_atomic(path, record)
    return record
