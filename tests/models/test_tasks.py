"""The bootstrap over test simulations against answers known in closed form, and the
confusion-matrix metrics against scikit-learn's."""

import numpy as np
import pytest
from sklearn.metrics import balanced_accuracy_score, confusion_matrix, f1_score

from brsbench.models.tasks import bootstrap_interval, bootstrap_metrics, confusion_metrics


def _grouped_case(n_groups=400, per_group=5, p=0.8):
    """``n_groups`` simulations of each class, ``per_group`` windows each; a share ``p`` of
    each class's simulations is called right in every window, the rest wrong in every one."""
    y = np.repeat(np.r_[np.zeros(n_groups, int), np.ones(n_groups, int)], per_group)
    right = np.tile(np.arange(n_groups) < round(p * n_groups), 2)
    pred = np.where(np.repeat(right, per_group), y, 1 - y)
    groups = np.repeat(np.arange(2 * n_groups), per_group)
    return groups, y, pred


def test_the_interval_of_a_balanced_accuracy_is_its_binomial_closed_form():
    # each class's recall is a share p of n simulations: sd sqrt(p (1-p) / n); balanced
    # accuracy is the mean of two independent recalls, sd sqrt(p (1-p) / n) / sqrt(2)
    n, p = 400, 0.8
    groups, y, pred = _grouped_case(n, 5, p)
    lo, hi = bootstrap_interval(groups, y, pred, 2)["balanced_accuracy"]
    half = 1.96 * np.sqrt(p * (1 - p) / n) / np.sqrt(2)
    assert (lo + hi) / 2 == pytest.approx(p, abs=0.004)
    assert (hi - lo) / 2 == pytest.approx(half, rel=0.12)


def test_windows_of_one_simulation_move_together():
    # the same windows counted as independent give an interval sqrt(5) too narrow
    groups, y, pred = _grouped_case(400, 5, 0.8)
    by_sim = np.diff(bootstrap_interval(groups, y, pred, 2)["balanced_accuracy"])[0]
    by_window = np.diff(bootstrap_interval(np.arange(len(y)), y, pred, 2)
                        ["balanced_accuracy"])[0]
    assert by_sim / by_window == pytest.approx(np.sqrt(5), rel=0.15)


def test_perfect_predictions_have_a_zero_width_interval_and_draws_are_paired():
    groups, y, _ = _grouped_case(50, 3, 1.0)
    assert bootstrap_interval(groups, y, y, 2) == {"macro_f1": [1.0, 1.0],
                                                    "balanced_accuracy": [1.0, 1.0]}
    # the same test set gives the same draws: a model against itself differs by exactly 0
    _, _, pred = _grouped_case(50, 3, 0.7)
    a = bootstrap_metrics(groups, y, pred, 2)["macro_f1"]
    assert a.shape == (1000,) and np.array_equal(a, bootstrap_metrics(groups, y, pred, 2)
                                                 ["macro_f1"])


def test_confusion_metrics_are_scikit_learns():
    rng = np.random.default_rng(3)
    y = rng.integers(0, 4, 500)
    pred = np.where(rng.random(500) < 0.6, y, rng.integers(0, 4, 500))
    m = confusion_metrics(confusion_matrix(y, pred, labels=range(4)).astype(float))
    assert m["macro_f1"] == pytest.approx(f1_score(y, pred, average="macro"))
    assert m["balanced_accuracy"] == pytest.approx(balanced_accuracy_score(y, pred))
