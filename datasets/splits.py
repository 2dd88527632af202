"""Leakage-free splits: every part holds whole simulations, never a window of one on two sides.
(An imported dataset's readings of one file, e.g. a CWRU file at two accelerometers, are one
group; ``_group_ids``.)

All windows of one clean simulation (all its windows, at all its SNRs) share a ``sim_id``; a
split assigns simulations, not rows, to ``train``, ``val`` and ``test``. Model selection (early
stopping, hyper-parameters) uses ``val`` only, which is always drawn from the training
distribution; ``test`` is the shifted one.

``iid``: random simulations, stratified by defect size (and location, where the dataset has a
``defect_location`` column). ``speed_shift``: the highest speeds are
unseen in training. ``clearance_shift``: the largest clearances likewise. ``noise_shift``: train
and validate at high SNR, test at low SNR (on simulations held out of training).
``size_shift`` (detection): train on the larger defects, test on smaller, unseen ones (healthy
simulations are split at random across the parts). ``sim2real``: train and validate on this
dataset (its simulations split as ``iid`` by the first two fractions), test on another, real
one (the harness reads it from ``split.test_dir``): this dataset's test part is empty. Its
validation is, by default, a **rig shift** (``validation='rig_shift'``, ``rig_shift_region``):
the simulations whose randomised rig lies beyond a cap of the rig space that no training
simulation reaches, so that early stopping and model choice score on machines no model trained
on; ``validation='random'`` draws it as ``iid`` does.
"""

from __future__ import annotations

import math

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from brsbench.errors import UserError

SPLITS = ("iid", "speed_shift", "noise_shift", "clearance_shift", "size_shift", "sim2real")
PARTS = ("train", "val", "test")
#: how ``sim2real`` validates: on rigs no training simulation reaches, or at random
VALIDATIONS = ("rig_shift", "random")
#: randomised keys that describe the defect, not the machine: left out of the rig space
NOT_RIG = ("defect_model.",)


@dataclass(frozen=True)
class Split:
    """Row indices of each part, and what the split held out (for the results' record)."""

    name: str
    train: np.ndarray
    val: np.ndarray
    test: np.ndarray
    held_out: str

    def part(self, name: str) -> np.ndarray:
        return getattr(self, name)


def _group_ids(labels: Mapping[str, np.ndarray]) -> np.ndarray:
    """Each row's group: its ``sim_id``, except that in an imported dataset (``source_file``)
    the readings of one file (the CWRU baseline 97 at both accelerometers, ``cwru_sensor=
    near``) are one run and share the group of the file's first reading. A dataset with one
    reading per file keeps its sim_ids, and its splits do not move."""
    sim = np.asarray(labels["sim_id"])
    if "source_file" not in labels or len(sim) == 0:
        return sim
    files = np.asarray(labels["source_file"]).astype(str)
    names, inverse = np.unique(files, return_inverse=True)
    inverse = inverse.ravel()
    if len(names) == len(np.unique(sim)):
        return sim
    lowest = np.full(len(names), np.iinfo(np.int64).max)
    np.minimum.at(lowest, inverse, sim.astype(np.int64))
    return lowest[inverse].astype(sim.dtype)


def _groups(labels: Mapping[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Unique groups (:func:`_group_ids`) and the row index of each one's first row."""
    uniq, first = np.unique(_group_ids(labels), return_index=True)
    return uniq, first


def _stratified(ids: np.ndarray, strata: np.ndarray, fractions, rng) -> list[np.ndarray]:
    """Split ids into len(fractions) parts with each stratum spread evenly across them.

    Every id gets a position in [0, 1): its rank within its (shuffled) stratum, centred.
    Cutting the ids sorted by position at the cumulative fractions keeps each stratum's share
    in every part, and leaves no part empty while there are at least as many ids as parts.
    """
    pos = np.empty(len(ids))
    for s in np.unique(strata):
        idx = np.flatnonzero(strata == s)
        pos[idx[rng.permutation(len(idx))]] = (np.arange(len(idx)) + 0.5) / len(idx)
    order = ids[np.lexsort((rng.random(len(ids)), pos))]
    n = len(ids)
    cuts = np.round(np.cumsum(fractions) / np.sum(fractions) * n).astype(int)
    if n >= len(fractions):  # at least one id per part
        for k in range(len(cuts) - 1):
            cuts[k] = min(max(cuts[k], (cuts[k - 1] if k else 0) + 1), n - (len(cuts) - 1 - k))
    bounds = np.r_[0, cuts]
    return [np.sort(order[bounds[k]:bounds[k + 1]]) for k in range(len(fractions))]


def _by_value(ids: np.ndarray, values: np.ndarray, sizes: np.ndarray, what: str, rng,
              val_fraction: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
    """Test: the simulations whose ``values`` lie in the top quarter of distinct values (at
    least one value); the rest split into train and val, stratified by defect size."""
    distinct = np.unique(values)
    if len(distinct) < 2:
        raise UserError(f"a {what} shift needs at least two distinct {what} values in the "
                        f"dataset, got {distinct.tolist()}; use a dataset that sweeps {what}")
    n_test = max(1, int(round(len(distinct) / 4)))
    threshold = distinct[-n_test]
    test = ids[values >= threshold]
    below = values < threshold
    train, val = _stratified(ids[below], sizes[below], (1.0 - val_fraction, val_fraction), rng)
    held = f"{what} >= {threshold:g}"
    return train, val, np.sort(test), held


def _strata(labels: Mapping[str, np.ndarray], first: np.ndarray,
            defect_mm: np.ndarray) -> np.ndarray:
    """What validation (and the random splits) stratify by, per simulation: the defect size,
    and its location where the dataset has a ``defect_location`` column (a sweep placing
    defects beyond the ball), so that every part holds each location. A dataset without the
    column is stratified by size alone, as before it: its parts do not move."""
    if "defect_location" not in labels:
        return defect_mm
    where = np.asarray(labels["defect_location"]).astype(str)[first]
    pairs = np.stack([np.unique(defect_mm, return_inverse=True)[1].ravel(),
                      np.unique(where, return_inverse=True)[1].ravel()], axis=1)
    return np.unique(pairs, axis=0, return_inverse=True)[1].ravel().astype(np.float64)


def rig_space(randomized: list[dict] | None) -> list[dict]:
    """The randomised keys of a dataset (its metadata's ``randomized``: ``{key, column, low,
    high}`` each) that describe the machine: housings, mounts, the sensor's path, the
    measurement chain, the bearing where drawn; not the defect's own parameters
    (``defect_model.*``), which are the fault, not the rig. The metadata is a file someone
    else may have made: an entry that is not ``{key: str, column: str, low: number, high:
    number}`` (with ``scale`` linear or log and ``group`` a name, where given) is refused by
    its index, before any split is made."""
    return [r for r in checked_randomized(randomized) if not r["key"].startswith(NOT_RIG)]


def checked_randomized(randomized) -> list[dict]:
    """A dataset's metadata ``randomized`` as a list of ``{key: str, column: str, low: number,
    high: number}`` entries (``scale`` linear or log, ``group`` a name, where given), or a
    refusal naming the first entry that is not: the metadata is a file someone else may have
    made."""
    if randomized is None:
        return []
    if not isinstance(randomized, list):
        raise _bad_randomized("", randomized, "a list of entries")
    for i, r in enumerate(randomized):
        if not isinstance(r, dict):
            raise _bad_randomized(f"[{i}]", r, "a mapping {key, column, low, high}")
        for name in ("key", "column"):
            if not isinstance(r.get(name), str) or not r[name]:
                raise _bad_randomized(f"[{i}].{name}", r.get(name), "a non-empty string")
        for name in ("low", "high"):
            v = r.get(name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise _bad_randomized(f"[{i}].{name}", v, "a finite number")
        if r.get("scale", "linear") not in ("linear", "log"):
            raise _bad_randomized(f"[{i}].scale", r.get("scale"), "linear or log")
        if r.get("group") is not None and not isinstance(r["group"], str):
            raise _bad_randomized(f"[{i}].group", r.get("group"), "a name")
    return randomized


def _bad_randomized(where: str, value, want: str) -> UserError:
    return UserError(f"the dataset's metadata randomized{where} = {value!r} is not {want}; the "
                     "dataset is damaged or was not written by brsbench-generate: regenerate "
                     "it, or pass split.validation=random")


def _rig_coordinates(labels: Mapping[str, np.ndarray], first: np.ndarray,
                     rig: list[dict]) -> np.ndarray:
    """Each simulation's rig keys scaled to [0, 1] over their randomised ranges, or a refusal
    naming the key (a column the labels lack, a value not finite)."""
    u = np.empty((len(first), len(rig)))
    for k, r in enumerate(rig):
        if r["column"] not in labels:
            raise UserError(f"split.validation=rig_shift: the dataset randomises {r['key']} but "
                            f"its labels have no column {r['column']!r}; regenerate it, or "
                            "pass split.validation=random")
        col = np.asarray(labels[r["column"]], dtype=np.float64)[first]
        if not np.isfinite(col).all():
            raise UserError(f"split.validation=rig_shift: column {r['column']!r} holds values "
                            "that are not finite; regenerate the dataset, or pass "
                            "split.validation=random")
        if not r["high"] > r["low"]:
            u[:, k] = 0.5
        elif r.get("scale") == "log":  # drawn log-uniformly: its place in the log range
            if not (r["low"] > 0 and (col > 0).all()):
                raise UserError(f"split.validation=rig_shift: {r['key']} is drawn "
                                "log-uniformly, but its range or column holds a value <= 0; "
                                "the dataset is damaged: regenerate it, or pass "
                                "split.validation=random")
            u[:, k] = np.log(col / r["low"]) / np.log(r["high"] / r["low"])
        else:
            u[:, k] = (col - r["low"]) / (r["high"] - r["low"])
    return u


def _merged_groups(u: np.ndarray, rig: list[dict]) -> tuple[np.ndarray, list[str]]:
    """The rig coordinates with each ``group`` of keys drawn together as one (their mean:
    one draw, one quantile of each range), so that a group counts as one direction of the
    rig space, not one per key; and each coordinate's name (a key, or ``group <name>``)."""
    cols: dict[str, list[int]] = {}  # a coordinate's name -> its keys' columns, in order
    for k, r in enumerate(rig):
        name = str(r["key"]) if r.get("group") is None else f"group {r['group']}"
        cols.setdefault(name, []).append(k)
    names = list(cols)
    # a key of zero width (low = high) sits at 1/2 whatever the draw: leave it out of its
    # group's mean unless the whole group is such
    wide = [[k for k in cols[n] if rig[k]["high"] > rig[k]["low"]] or cols[n] for n in names]
    return np.stack([u[:, c].mean(axis=1) for c in wide], axis=1), names


def _top(score: np.ndarray, count: int, tie: np.ndarray) -> np.ndarray:
    """The indices of the ``count`` largest scores (ties broken by ``tie``)."""
    return np.lexsort((tie, -score))[:count]


def rig_shift_region(labels: Mapping[str, np.ndarray], first: np.ndarray, rig: list[dict],
                     seed: int, fraction: float,
                     strata: np.ndarray | None = None) -> tuple[np.ndarray, str]:
    """Per simulation, whether its rig lies in the held-out cap of the rig space, and what
    the cap is.

    Each rig key is scaled to ``u`` in [0, 1] over its randomised range (the keys of one
    ``group``, drawn together, as one coordinate: ``_merged_groups``); a corner of that cube
    is drawn from the split's seed (each coordinate's end, low or high: ``w`` = -1 or +1),
    and a rig's reach toward it is ``s = mean_k w_k (u_k - 1/2)``. The cap is the
    ``fraction`` of the simulations of largest reach (ties broken by a seeded draw): no training rig leans as far
    toward that corner, all its keys taken together, as any validation rig does. It is a
    joint shift, not an extrapolation in any one key (each key of a validation rig stays in
    the range the training rigs cover; on ``cwru`` the validation rigs sit about a tenth of
    each range further toward the corner on average): a new machine differs from the trained
    ones in all its resonances, dampings, gains and noise at once, in a combination none of
    them had. The seed fixes the corner, so every model and seed validates on the same rigs.
    Where one cut would leave a stratum (``strata``: a class) out of validation or training
    (a small dataset), each stratum's own cap is taken instead, and the description says so."""
    u, names = _merged_groups(_rig_coordinates(labels, first, rig), rig)
    rng = np.random.default_rng([seed, 0x816])
    corner = np.where(rng.random(len(names)) < 0.5, -1.0, 1.0)
    tie = rng.random(len(first))
    s = (u - 0.5) @ corner / len(names)
    if np.ptp(s) == 0.0:
        raise UserError("split.validation=rig_shift: every simulation has the same rig (the "
                        "randomised rig keys do not vary; randomize_width=0?); randomise them, "
                        "or pass split.validation=random")
    n = len(s)
    held = np.zeros(n, bool)
    held[_top(s, int(np.clip(round(fraction * n), 1, n - 1)), tie)] = True
    ends = ", ".join(f"{name} {'high' if w > 0 else 'low'}" for name, w in zip(names, corner))
    where = (f"rigs toward the corner ({ends}) of the {len(names)} randomised rig keys"
             if len(names) == len(rig) else
             f"rigs toward the corner ({ends}) of the {len(names)} directions of the rig space "
             f"({len(rig)} randomised rig keys, each group as one)")
    strata = np.zeros(n) if strata is None else np.asarray(strata)
    every = set(np.unique(strata))
    if set(strata[held]) == every and set(strata[~held]) == every:
        return held, f"{where}: the {held.sum()} of largest reach (>= {s[held].min():.4f})"
    held[:] = False
    for c in every:
        idx = np.flatnonzero(strata == c)
        if len(idx) < 2:
            raise UserError(f"split.validation=rig_shift: a class has {len(idx)} simulation, "
                            "too few to hold one out; use a dataset with more simulations, "
                            "or pass split.validation=random")
        count = int(np.clip(round(fraction * len(idx)), 1, len(idx) - 1))
        held[idx[_top(s[idx], count, tie[idx])]] = True
    return held, f"{where}: per class, the {fraction:.0%} of largest reach (a small dataset)"


def make_split(labels: Mapping[str, np.ndarray], name: str, seed: int = 0,
               fractions: tuple[float, float, float] = (0.6, 0.2, 0.2),
               high_snr_db: float = 10.0, low_snr_db: float = 0.0,
               validation: str = "random", rig: list[dict] | None = None) -> Split:
    """Rows of each part for split ``name`` over the label columns ``labels``.

    ``labels`` maps column names to arrays (``sim_id``, ``defect_mm``, ``speed_rpm``,
    ``clearance_um``, ``snr_db``: ``read_labels(ds).to_pydict()`` or a pandas frame).
    ``seed`` is the split's own (the benchmark passes ``split_seed``, fixed by default, not
    the model's), so every model and seed is tested on the same simulations; validation is
    stratified by defect size on every split but ``sim2real`` with ``validation='rig_shift'``,
    which validates on the rigs of ``rig_shift_region`` over the rig keys ``rig``
    (``rig_space`` of the dataset's metadata), or refuses a dataset that randomises none.
    """
    if name not in SPLITS:
        raise UserError(f"split must be one of {list(SPLITS)}, got {name!r}")
    if validation not in VALIDATIONS:
        raise UserError(f"split.validation={validation!r} is not a validation scheme; choose "
                        f"among {list(VALIDATIONS)} (rig_shift: sim2real only)")
    if validation != "random" and name != "sim2real":
        raise UserError(f"split.validation={validation!r} is for split=sim2real only; "
                        f"split={name} validates at random (drop the key)")
    rng = np.random.default_rng([seed, SPLITS.index(name)])
    ids, first = _groups(labels)
    per_sim = {k: np.asarray(labels[k])[first] for k in ("defect_mm", "speed_rpm",
                                                           "clearance_um")}
    strata = _strata(labels, first, per_sim["defect_mm"])
    sim = _group_ids(labels)
    snr = np.asarray(labels["snr_db"], dtype=np.float64)
    val_fraction = fractions[1] / (fractions[0] + fractions[1])

    if name == "iid":
        train, val, test = _stratified(ids, strata, fractions, rng)
        held = "random simulations"
    elif name == "sim2real":
        test = np.array([], dtype=ids.dtype)
        held = "the real dataset of split.test_dir (every window the task poses)"
        if validation == "rig_shift":
            if not rig:
                raise UserError(
                    "split.validation=rig_shift validates on rigs unlike any in training, but "
                    "this dataset randomises no rig key (randomize: housings, sensor, "
                    "measurement); generate a preset that does (dataset=cwru) or pass "
                    "split.validation=random")
            region, where = rig_shift_region(labels, first, rig, seed, val_fraction, strata)
            train, val = ids[~region], ids[region]
            held += f"; validation: {where}"
        else:
            train, val = _stratified(ids, strata, fractions[:2], rng)
    elif name in ("speed_shift", "clearance_shift"):
        key = "speed_rpm" if name == "speed_shift" else "clearance_um"
        train, val, test, held = _by_value(ids, per_sim[key], strata, key, rng, val_fraction)
    elif name == "size_shift":
        sizes = np.unique(per_sim["defect_mm"][per_sim["defect_mm"] > 0])
        if len(sizes) < 2:
            raise UserError(f"size_shift needs at least two defect sizes, got {sizes.tolist()}")
        n_small = max(1, int(round(len(sizes) / 3)))
        small = sizes[:n_small]
        healthy = ids[per_sim["defect_mm"] == 0]
        h_train, h_val, h_test = _stratified(healthy, np.zeros(len(healthy)), fractions, rng)
        big = per_sim["defect_mm"] > small[-1]
        l_train, l_val = _stratified(ids[big], strata[big],
                                     (1.0 - val_fraction, val_fraction), rng)
        train = np.sort(np.r_[h_train, l_train])
        val = np.sort(np.r_[h_val, l_val])
        test = np.sort(np.r_[h_test, ids[np.isin(per_sim["defect_mm"], small)]])
        held = f"defect_mm <= {small[-1]:g} (and healthy)"
    else:  # noise_shift: simulations split at random; rows by SNR
        train, val, test = _stratified(ids, strata, fractions, rng)
        high, low = snr >= high_snr_db, snr <= low_snr_db
        if not high.any() or not low.any():
            raise UserError(f"noise_shift needs rows at SNR >= {high_snr_db:g} dB and <= "
                            f"{low_snr_db:g} dB; this dataset has {np.unique(snr).tolist()}")
        rows = {
            "train": np.flatnonzero(np.isin(sim, train) & high),
            "val": np.flatnonzero(np.isin(sim, val) & high),
            "test": np.flatnonzero(np.isin(sim, test) & low),
        }
        return Split(name, **rows, held_out=f"train/val SNR >= {high_snr_db:g} dB, "
                                            f"test SNR <= {low_snr_db:g} dB")
    rows = {p: np.flatnonzero(np.isin(sim, ids_)) for p, ids_ in
            (("train", train), ("val", val), ("test", test))}
    return Split(name, **rows, held_out=held)
