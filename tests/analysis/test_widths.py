"""Whether a dataset's widths order its windows (docs/model.md section 25): the ordered-cut
bound against an exhaustive search, on orders known by construction, and on the real CWRU
ball files, whose widths no level or impulsiveness orders."""

import itertools
import math

import numpy as np
import pytest

from brsbench.analysis.widths import ordered_bound, width_orders
from brsbench.errors import UserError
from brsbench.models.tasks import macro_f1
from realdata import CWRU_DIR, needs_cwru


def brute(v, c, k):
    """The best ordered macro-F1 over every placement of the cuts (rising, then falling)."""
    best = -1.0
    for sign in (1.0, -1.0):
        s = np.sort(np.unique(sign * v))
        places = np.r_[-np.inf, (s[:-1] + s[1:]) / 2, np.inf]
        for cuts in itertools.combinations_with_replacement(places, k - 1):
            pred = np.searchsorted(np.asarray(cuts), sign * v, side="right")
            best = max(best, macro_f1(c, pred))
    return best


def called(v, bound):
    """Each window's class under a bound's cuts."""
    if bound["direction"] == "rising":
        return np.searchsorted(np.asarray(bound["cuts"]), v, side="right")
    return np.searchsorted(-np.asarray(bound["cuts"]), -v, side="right")


@pytest.mark.parametrize("seed", range(6))
def test_the_bound_is_the_best_ordered_cut(seed):
    rng = np.random.default_rng(seed)
    n, k = 11, 3
    v = np.round(rng.normal(size=n), 1)  # ties among the values
    c = rng.permutation(np.r_[np.arange(k), rng.integers(0, k, n - k)])
    b = ordered_bound(v, c, k)
    assert b["macro_f1"] == pytest.approx(brute(v, c, k), abs=1e-12)
    # its cuts call the windows at the score it reports, class by class
    pred = called(v, b)
    assert macro_f1(c, pred) == pytest.approx(b["macro_f1"], abs=1e-12)
    assert len(b["cuts"]) == k - 1 and len(b["f1"]) == k
    assert np.mean(b["f1"]) == pytest.approx(b["macro_f1"], abs=1e-12)


def test_a_statistic_in_the_classes_order_sizes_them_all():
    v = np.r_[0.1, 0.2, 1.1, 1.3, 2.0, 2.2]
    c = np.array([0, 0, 1, 1, 2, 2])
    up = ordered_bound(v, c, 3)
    assert up["macro_f1"] == 1.0 and up["direction"] == "rising"
    assert up["cuts"] == [1.1, 2.0]  # each the first value its class takes
    down = ordered_bound(-v, c, 3)
    assert down["macro_f1"] == 1.0 and down["direction"] == "falling"
    assert down["cuts"] == [-1.1, -2.0]
    assert (called(-v, down) == c).all()
    # out of order, the middle class cannot be had with both ends
    mixed = ordered_bound(np.r_[0.1, 0.2, 2.0, 2.2, 1.1, 1.3], c, 3)
    assert mixed["macro_f1"] < 1.0


def test_the_cuts_hold_between_values_a_rounding_apart():
    """Two values one float apart, or near the largest float: the cuts call the windows at
    the score given (a midpoint would round onto the lower value, or overflow)."""
    for v in (np.r_[1.0, np.nextafter(1.0, 2.0)], np.r_[1e308, 1.7e308]):
        for c in (np.array([0, 1]), np.array([1, 0])):
            b = ordered_bound(v, c, 2)
            assert b["macro_f1"] == 1.0
            assert macro_f1(c, called(v, b)) == 1.0


def test_a_constant_statistic_calls_one_class():
    c = np.array([0, 0, 0, 0, 1, 2])
    b = ordered_bound(np.zeros(6), c, 3)
    # every window called class 0: F1 2*4/(4+6) for it, 0 for the others
    assert b["macro_f1"] == pytest.approx(0.8 / 3)
    assert b["f1"] == pytest.approx([0.8, 0.0, 0.0])
    assert b["cuts"] == [math.inf, math.inf]


def test_bad_input_is_refused_by_what_is_wrong():
    c = np.array([0, 1, 2])
    with pytest.raises(UserError, match="window 1 is nan"):
        ordered_bound([0.0, math.nan, 1.0], c, 3)
    with pytest.raises(UserError, match=r"no window of the classes \[3\]"):
        ordered_bound([0.0, 1.0, 2.0], c, 4)
    with pytest.raises(UserError, match=r"lie in 0\.\.1"):
        ordered_bound([0.0, 1.0, 2.0], c, 2)
    with pytest.raises(UserError, match="one value and one class a window"):
        ordered_bound([0.0, 1.0], c, 3)
    with pytest.raises(UserError, match="must be integers"):
        ordered_bound([0.0, 1.0, 2.0], np.array([0.0, 1.0, 2.0]), 3)
    with pytest.raises(UserError, match="n_classes must be an integer >= 2"):
        ordered_bound([0.0, 1.0, 2.0], c, 1)
    with pytest.raises(UserError, match="one width a window"):
        width_orders({"x": np.arange(3.0)}, c, [0.0, 0.2], ["h", "a", "b"])
    with pytest.raises(UserError, match="statistic 'x'"):
        width_orders({"x": np.r_[0.0, math.inf, 1.0]}, c, [0.0, 0.2, 0.4], ["h", "a", "b"])


def test_width_orders_read_each_statistic():
    rng = np.random.default_rng(0)
    c = np.repeat(np.arange(4), 30)
    widths = np.array([0.0, 0.2, 0.4, 0.6])[c]
    grows = widths + 0.05 * rng.normal(size=c.size)
    flat = np.ones(c.size)
    rows = width_orders({"grows": grows, "flat": flat}, c, widths, ["healthy", "a", "b", "c"])
    assert [r["statistic"] for r in rows] == ["grows", "flat"]
    g, f = rows
    assert g["spearman"] > 0.9 and g["bound"]["macro_f1"] > 0.95
    assert g["bound"]["direction"] == "rising"
    assert list(g["medians"]) == ["healthy", "a", "b", "c"]
    assert g["medians"]["c"] == pytest.approx(0.6, abs=0.03)
    assert math.isnan(f["spearman"]) and f["bound"]["macro_f1"] < 0.2


@needs_cwru
def test_cwru_ball_widths_are_not_ordered_by_their_level():
    """The real drive-end ball files' RMS does not rise with the width from 0.007 to 0.021 in
    (each width its own bearing): the 0.014 in files no louder than the 0.007 in, the 0.021 in
    the quietest, where a simulated pit's depth raises the level with each step."""
    from scipy.io import loadmat

    def rms(n):
        mat = loadmat(CWRU_DIR / f"{n}.mat")
        x = next(v for k, v in mat.items() if k.endswith("_DE_time"))
        return float(np.sqrt(np.mean(np.asarray(x, dtype=np.float64) ** 2)))

    by_width = {w: np.median([rms(n) for n in files]) for w, files in
                {0.1778: (118, 119, 120, 121), 0.3556: (185, 186, 187, 188),
                 0.5334: (222, 223, 224, 225)}.items()}
    assert by_width[0.3556] < 1.05 * by_width[0.1778]  # 0.142 and 0.143 g: no rise
    assert by_width[0.5334] < 0.9 * min(by_width[0.1778], by_width[0.3556])  # 0.124 g


@pytest.mark.parametrize("seed", range(4))
def test_any_order_is_the_best_over_every_order_of_the_classes(seed):
    """The subset programme against every permutation of the classes, each bounded in order;
    never below the classes' own order; its order and F1s score as it says."""
    from brsbench.analysis.widths import any_order_bound

    rng = np.random.default_rng(seed)
    n, k = 14, 4
    v = np.round(rng.normal(size=n), 1)
    c = rng.permutation(np.r_[np.arange(k), rng.integers(0, k, n - k)])
    perms = max(ordered_bound(v, np.asarray(p)[c], k)["macro_f1"]
                for p in itertools.permutations(range(k)))
    b = any_order_bound(v, c, k)
    assert b["macro_f1"] == pytest.approx(perms, abs=1e-12)
    assert b["macro_f1"] >= ordered_bound(v, c, k)["macro_f1"] - 1e-12
    assert sorted(b["order"]) == list(range(k))
    assert np.mean(b["f1"]) == pytest.approx(b["macro_f1"], abs=1e-12)
    # the order it names, bounded in that order, scores what it says
    rank = np.argsort(b["order"])  # class -> its place from the lowest interval
    assert ordered_bound(v, rank[c], k)["macro_f1"] == pytest.approx(b["macro_f1"], abs=1e-12)


def test_any_order_finds_an_order_the_classes_do_not_follow():
    from brsbench.analysis.widths import ANY_ORDER_MAX_CLASSES, any_order_bound

    c = np.array([0, 0, 1, 1, 2, 2])
    v = np.r_[0.1, 0.2, 2.0, 2.2, 1.1, 1.3]  # class 2 sits between 0 and 1
    assert ordered_bound(v, c, 3)["macro_f1"] < 1.0
    b = any_order_bound(v, c, 3)
    assert b["macro_f1"] == 1.0 and b["order"] == [0, 2, 1]
    n = ANY_ORDER_MAX_CLASSES + 1
    with pytest.raises(UserError, match=f"n_classes is {n}"):
        any_order_bound(np.arange(n, dtype=float), np.arange(n), n)


def test_the_rank_correlation_reads_the_ball_windows_alone():
    """Healthy windows are not a width: a statistic loudest when healthy and rising with the
    width among the faults correlates with it as the faults' ranks do (below 1 for the ties
    of each width), not as every window's would (below 0)."""
    from scipy.stats import spearmanr

    c = np.repeat(np.arange(4), 5)
    widths = np.array([0.0, 0.2, 0.4, 0.6])[c]
    v = np.where(c == 0, 10.0, widths) + np.linspace(0, 0.01, c.size)
    (row,) = width_orders({"v": v}, c, widths, ["healthy", "a", "b", "c"])
    faulty = c > 0
    assert row["spearman"] == pytest.approx(spearmanr(widths[faulty], v[faulty]).statistic)
    assert row["spearman"] > 0.9 and spearmanr(widths, v).statistic < 0
    with pytest.raises(UserError, match="the width of window 3 is nan"):
        width_orders({"v": v}, c, np.where(np.arange(c.size) == 3, np.nan, widths),
                     ["healthy", "a", "b", "c"])
