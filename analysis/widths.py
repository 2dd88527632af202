"""Whether a dataset's defect widths order its windows as the physics does (docs/model.md
section 25).

A sizer trained on simulations reads a width from what grows with it there: eq. 1's pit
deepens with the square of its width (its deepest point ``Dw/2 (1 - cos(theta_R/2))``, about
``L^2 / (4 Dw)``), so a wider defect drives the contact harder and its impacts stand out
more. ``ordered_bound`` says how well one statistic could size a dataset at best: its windows
cut into the size classes in their order (healthy, then the widths, narrowest first), rising
or falling, at the cuts that score best on the dataset's own labels (macro-F1 over the
classes, the size aim's measure). It bounds any sizer whose call steps through the classes
in their order (or its reverse) as that statistic grows, window by window, the labels
themselves read to place its cuts: where no statistic orders a dataset's widths, none can be
sized by a reading that follows the physics' order in one (a sizer that gives the classes the
statistic's intervals in another order can score more: ``any_order_bound`` gives that, the
classes in whichever order scores best). ``width_orders`` reads them for each of several
statistics, with each class's median and the rank correlation of the statistic with the
width over the defective windows. Nothing is fitted to be used: the labels
are read to bound and to describe, never to make a model.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np
from scipy.stats import spearmanr

from brsbench.errors import UserError

#: the orders ``ordered_bound`` tries: the statistic rising with the class, and falling
DIRECTIONS = ("rising", "falling")


def _check(values, classes, n_classes: int, where: str) -> tuple[np.ndarray, np.ndarray]:
    v = np.asarray(values, dtype=np.float64)
    c = np.asarray(classes)
    if v.ndim != 1 or c.shape != v.shape:
        raise UserError(f"{where}: give one value and one class a window (1-D, of one "
                        f"length), got shapes {v.shape} and {c.shape}")
    if not (isinstance(n_classes, (int, np.integer)) and n_classes >= 2):
        raise UserError(f"{where}: n_classes must be an integer >= 2, got {n_classes!r}")
    if not np.all(np.isfinite(v)):
        i = int(np.flatnonzero(~np.isfinite(v))[0])
        raise UserError(f"{where}: the value of window {i} is {float(v[i])!r}; give finite "
                        "values")
    if c.size and not np.issubdtype(c.dtype, np.integer):
        raise UserError(f"{where}: classes must be integers 0..{n_classes - 1}, got dtype "
                        f"{c.dtype}")
    c = c.astype(np.int64)
    if c.size and (c.min() < 0 or c.max() >= n_classes):
        raise UserError(f"{where}: classes must lie in 0..{n_classes - 1}, got {c.min()} to "
                        f"{c.max()}; leave out the windows of no class")
    empty = [k for k in range(n_classes) if not (c == k).any()]
    if empty:
        raise UserError(f"{where}: no window of the classes {empty}; a class's F1 needs its "
                        "windows (give n_classes the classes the windows hold)")
    return v, c


def _best_cuts(v: np.ndarray, c: np.ndarray, n_classes: int) -> tuple[float, list, list]:
    """The ordered cuts of ``v`` (class k on the k-th interval, rising) of the highest
    macro-F1, exactly, by dynamic programming over the places between distinct values: a
    class's F1 reads its own interval only (``2 TP / (n_k + predicted_k)``), so the best
    score of the first k classes up to each place is the best over where the k-th starts."""
    order = np.argsort(v, kind="stable")
    v, c = v[order], c[order]
    n = v.size
    pos = np.r_[0, np.flatnonzero(np.diff(v) > 0) + 1, n]  # cut places, between values
    m = pos.size
    sizes = np.bincount(c, minlength=n_classes).astype(np.float64)
    best = np.full(m, -np.inf)
    best[0] = 0.0
    back = np.zeros((n_classes, m), dtype=np.int64)
    for k in range(n_classes):
        cum = np.r_[0.0, np.cumsum(c == k)][pos]
        new = np.full(m, -np.inf)
        for j in range(m):
            # class k on [pos[a], pos[j]) for every a <= j (a == j: it is predicted nowhere)
            tp = cum[j] - cum[:j + 1]
            pred = pos[j] - pos[:j + 1]
            total = best[:j + 1] + 2.0 * tp / (sizes[k] + pred)
            a = int(np.argmax(total))
            new[j], back[k, j] = total[a], a
        best = new
    cuts, f1, j = [], [], m - 1
    for k in range(n_classes - 1, -1, -1):
        a = int(back[k, j])
        lo, hi = pos[a], pos[j]
        f1.append(float(2.0 * np.sum(c[lo:hi] == k) / (sizes[k] + hi - lo)))
        if k:  # the lowest value class k takes (no rounding between two values)
            cuts.append(float(v[lo]) if lo < n else math.inf)
        j = a
    return float(best[m - 1] / n_classes), cuts[::-1], f1[::-1]


def ordered_bound(values, classes, n_classes: int) -> dict:
    """The best macro-F1 one statistic can size the windows at, in the classes' order.

    ``values`` (one a window) cut at ``n_classes - 1`` places, class ``k`` called on the k-th
    interval, the statistic ``rising`` with the class or ``falling``; the cuts are those of
    the highest macro-F1 over the classes ``classes`` (0 to ``n_classes - 1``, each held by a
    window), found exactly. An interval may be empty (its class then called nowhere: F1 0).
    ``{"macro_f1", "direction", "cuts", "f1"}``: ``cuts`` the ``n_classes - 1`` places in the
    statistic's units, each the first value its class takes: ``rising``, ascending, class k
    on ``[cuts[k-1], cuts[k])``; ``falling``, descending, class k on ``(cuts[k], cuts[k-1]]``
    (the first class below or above every cut, the last beyond; ``inf`` with the sign of the
    order where a class at the end is called nowhere); ``f1`` each class's. Ties go to
    ``rising``.

    It bounds a sizer whose call steps through the classes in their order (or its reverse)
    as the statistic grows, window by window; one that gives the classes the statistic's
    intervals in another order can score more."""
    v, c = _check(values, classes, n_classes, "ordered_bound")
    out = None
    for sign, name in zip((1.0, -1.0), DIRECTIONS):
        score, cuts, f1 = _best_cuts(sign * v, c, n_classes)
        if out is None or score > out["macro_f1"] + 1e-12:
            out = {"macro_f1": score, "direction": name,
                   "cuts": [sign * x for x in cuts], "f1": f1}
    return out


#: the most classes ``any_order_bound`` takes: it reads every subset of them
ANY_ORDER_MAX_CLASSES = 8


def any_order_bound(values, classes, n_classes: int) -> dict:
    """The best macro-F1 one statistic can size the windows at with its intervals given to
    the classes in whichever order scores best (the labels choosing the order and the cuts):
    what a reading of that statistic can part, physics' order or not. ``{"macro_f1",
    "order", "f1"}``: ``order`` the classes from the statistic's lowest interval to its
    highest (a class called nowhere still has its place), ``f1`` each class's, by class. Exact,
    by dynamic programming over the subsets of classes placed first (``2^K K M^2 / 2`` steps
    for ``M`` places between distinct values); up to ``ANY_ORDER_MAX_CLASSES`` classes."""
    v, c = _check(values, classes, n_classes, "any_order_bound")
    if n_classes > ANY_ORDER_MAX_CLASSES:
        raise UserError(f"any_order_bound: n_classes is {n_classes}; it reads every subset of "
                        f"the classes, {ANY_ORDER_MAX_CLASSES} at most: bound fewer classes")
    order = np.argsort(v, kind="stable")
    v, c = v[order], c[order]
    n = v.size
    pos = np.r_[0, np.flatnonzero(np.diff(v) > 0) + 1, n]
    m = pos.size
    sizes = np.bincount(c, minlength=n_classes).astype(np.float64)
    cums = [np.r_[0.0, np.cumsum(c == k)][pos] for k in range(n_classes)]
    start = np.full(m, -np.inf)
    start[0] = 0.0
    best, back = {0: start}, {}
    for subset in sorted(range(1, 1 << n_classes), key=lambda x: bin(x).count("1")):
        cur, arg = np.full(m, -np.inf), np.zeros((m, 2), dtype=np.int64)
        for k in (k for k in range(n_classes) if subset >> k & 1):
            prev = best[subset ^ (1 << k)]
            for j in range(m):
                total = prev[:j + 1] + 2.0 * (cums[k][j] - cums[k][:j + 1]) / (
                    sizes[k] + pos[j] - pos[:j + 1])
                a = int(np.argmax(total))
                if total[a] > cur[j]:
                    cur[j], arg[j] = total[a], (k, a)
        best[subset], back[subset] = cur, arg
    subset, j, placed, f1 = (1 << n_classes) - 1, m - 1, [], [0.0] * n_classes
    while subset:
        k, a = (int(x) for x in back[subset][j])
        lo, hi = pos[a], pos[j]
        f1[k] = float(2.0 * np.sum(c[lo:hi] == k) / (sizes[k] + hi - lo))
        placed.append(k)
        subset, j = subset ^ (1 << k), a
    return {"macro_f1": float(best[(1 << n_classes) - 1][m - 1] / n_classes),
            "order": placed[::-1], "f1": f1}


def width_orders(statistics: Mapping[str, np.ndarray], classes, widths_mm,
                 class_names: Sequence[str], any_order: bool = False) -> list[dict]:
    """For each statistic (name to one value a window): each class's median (``medians``, in
    ``class_names``' order: the size classes, healthy first), ``spearman``, the rank
    correlation of the statistic with the width ``widths_mm`` over the defective windows
    (class > 0; NaN where either is constant), and its ``ordered_bound`` (``bound``: macro_f1,
    direction, cuts, f1); with ``any_order``, its ``any_order_bound`` too (``any_order``).
    Rows in the statistics' order."""
    names = list(class_names)
    c = np.asarray(classes)
    w = np.asarray(widths_mm, dtype=np.float64)
    if w.shape != c.shape:
        raise UserError(f"width_orders: give one width a window, got {w.size} for {c.size}")
    if not np.all(np.isfinite(w)):
        i = int(np.flatnonzero(~np.isfinite(w))[0])
        raise UserError(f"width_orders: the width of window {i} is {float(w[i])!r}; give "
                        "each window's defect width in mm (0 for a healthy one)")
    if not statistics:
        raise UserError("width_orders: give at least one statistic")
    rows = []
    for name, values in statistics.items():
        v, cc = _check(values, c, len(names), f"width_orders, statistic {name!r}")
        faulty = cc > 0
        rho = math.nan
        if np.ptp(v[faulty]) > 0 and np.ptp(w[faulty]) > 0:
            rho = float(spearmanr(w[faulty], v[faulty]).statistic)
        rows.append({"statistic": name,
                     "medians": {n: float(np.median(v[cc == k])) for k, n in enumerate(names)},
                     "spearman": rho, "bound": ordered_bound(v, cc, len(names)),
                     **({"any_order": any_order_bound(v, cc, len(names))} if any_order
                        else {})})
    return rows
