"""Are the project's estimators real scikit-learn estimators, and is the envelope rule's
threshold the brute-force optimum?"""

import numpy as np
import pytest
from sklearn.base import clone, is_classifier
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import FunctionTransformer

from brsbench.models.classical import EnvelopeRule, best_threshold
from brsbench.models.training import TorchClassifier


def _brute_force(score, positive):
    """The quadratic search the rule used to run: every candidate, lowest first."""
    cands = np.unique(score)
    best, best_t = -1.0, cands[0]
    pos, neg = score[positive], score[~positive]
    for t in np.r_[cands, cands[-1] + 1]:
        bacc = 0.5 * ((pos >= t).mean() + (neg < t).mean())
        if bacc > best:
            best, best_t = bacc, t
    return best_t


@pytest.mark.parametrize("seed", range(6))
def test_best_threshold_equals_the_brute_force_search(seed):
    rng = np.random.default_rng(seed)
    n = 300
    positive = rng.random(n) < 0.3
    score = rng.normal(positive * (seed / 2.0), 1.0)
    if seed % 2:  # ties: scores on a coarse grid
        score = np.round(score, 1)
    assert best_threshold(score, positive) == _brute_force(score, positive)


def test_best_threshold_on_a_separable_case():
    score = np.array([0.1, 0.2, 0.3, 0.9, 1.0])
    positive = np.array([False, False, False, True, True])
    assert best_threshold(score, positive) == 0.9
    # no threshold beats the trivial answer when the classes are reversed: nothing positive
    assert best_threshold(-score, positive) == _brute_force(-score, positive)


def test_envelope_rule_threshold_is_the_optimum_on_40000_rows():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(40_000, 2))
    y = (X.max(axis=1) + rng.normal(0, 0.5, 40_000) > 1).astype(int)
    rule = EnvelopeRule().fit(X, y)  # the quadratic search took about 1 s at this size
    score, pos = X.max(axis=1), y == 1
    t0 = rule.thresholds_[0]
    bacc = 0.5 * ((score[pos] >= t0).mean() + (score[~pos] < t0).mean())
    for t in np.quantile(score, np.linspace(0, 1, 201)):  # no threshold does better
        assert 0.5 * ((score[pos] >= t).mean() + (score[~pos] < t).mean()) <= bacc + 1e-12


def test_torch_classifier_is_a_scikit_learn_estimator():
    est = TorchClassifier(module="wdcnn", epochs=2, lr=3e-4, seed=5)
    params = est.get_params()
    assert params["epochs"] == 2 and params["lr"] == 3e-4 and params["seed"] == 5
    twin = clone(est)
    assert twin is not est and twin.get_params() == params
    est.set_params(epochs=1, checkpoint_path="x.pt")
    assert est.epochs == 1 and est.checkpoint_path == "x.pt" and twin.epochs == 2
    assert is_classifier(est) and is_classifier(Pipeline([("net", est)]))


def test_torch_classifier_trains_inside_a_pipeline():
    rng = np.random.default_rng(0)
    x = rng.standard_normal((32, 1, 2048)).astype(np.float32)
    y = np.r_[np.zeros(16), np.ones(16)].astype(int)
    x[y == 1, 0, ::64] += 5.0
    pipe = Pipeline([("scale", FunctionTransformer(lambda a: 2.0 * a)),
                     ("net", TorchClassifier(epochs=1, batch_size=8, device="cpu"))])
    pipe.fit(x, y)
    proba = pipe.predict_proba(x)
    assert proba.shape == (32, 2) and np.allclose(proba.sum(axis=1), 1.0, atol=1e-5)
    fresh = clone(pipe)
    with pytest.raises(Exception, match="not fitted"):
        fresh.predict_proba(x)
