"""Outside models without editing the package: a scikit-learn classifier, any estimator with
fit/predict_proba, and a torch module, from a module and a config directory of the user's."""

import json

import pytest

from brsbench.cli.bench import main as bench_main
from tinyset import TINY_NET

MODULE = '''
import numpy as np
import torch
from sklearn.base import BaseEstimator, ClassifierMixin

CALLS = []


class LoudIsFaulty(ClassifierMixin, BaseEstimator):
    """No seed, no sample rate: it must be built without them. It declares that its fit
    takes the training rows' groups and the validation windows, as a built-in model may."""

    brsbench_inputs = frozenset({"groups", "validation"})

    def __init__(self, quantile=0.5):
        self.quantile = quantile

    def fit(self, X, y, groups=None, X_val=None, y_val=None):
        CALLS.append({"rows": len(X), "groups": None if groups is None else len(set(groups)),
                      "val": None if X_val is None else len(X_val)})
        self.classes_ = np.unique(y)
        self.level_ = float(np.quantile(np.abs(X).mean(axis=(1, 2)), self.quantile))
        return self

    def predict_proba(self, X):
        p = (np.abs(X).mean(axis=(1, 2)) > self.level_).astype(float)
        return np.stack([1 - p, p], 1)
'''
MODULE += TINY_NET

CONFIGS = {
    "loud": """
name: loud
estimator:
  _target_: mymodels_outside.LoudIsFaulty
""",
    "extra_trees": """
name: extra_trees
estimator:
  _target_: brsbench.models.classical.on_features
  classifier: {_target_: sklearn.ensemble.ExtraTreesClassifier, n_estimators: 20}
""",
    "plain_lr": """
name: plain_lr
estimator:
  _target_: sklearn.pipeline.make_pipeline
  _args_:
    - {_target_: brsbench.models.features.TimeStats}
    - {_target_: sklearn.linear_model.LogisticRegression, max_iter: 500}
""",
    "tinynet": """
name: tinynet
estimator:
  _target_: brsbench.models.training.TorchClassifier
  module: {_target_: mymodels_outside.TinyNet, _partial_: true, width: 6}
  epochs: 2
  device: cpu
""",
}


@pytest.fixture
def outside(tmp_path, monkeypatch):
    (tmp_path / "mymodels_outside.py").write_text(MODULE)
    conf = tmp_path / "conf" / "model"
    conf.mkdir(parents=True)
    for name, text in CONFIGS.items():
        (conf / f"{name}.yaml").write_text(text)
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


@pytest.mark.parametrize("model", list(CONFIGS))
def test_an_outside_model_runs_through_brsbench_bench(model, outside, tiny_dir):
    import torch  # noqa: F401 (loaded, as in a board's worker after a torch model's run)

    results = outside / "results"
    bench_main(["--config-dir", str(outside / "conf"), f"data_dir={tiny_dir}", f"model={model}",
                f"results_dir={results}", "task=detect", "split=iid"])
    rec = json.loads((results / "detect" / "iid" / model / "seed0.json").read_text())
    assert rec["model"] == model and 0.0 <= rec["metrics"]["macro_f1"] <= 1.0
    # torch's settings are recorded for a model built on torch (the user's network, or a
    # class from a module that imports torch), never for one that is not, wherever it ran
    assert (rec["torch"] is None) == (model in ("extra_trees", "plain_lr"))
    if model == "loud":
        import mymodels_outside
        import numpy as np

        from brsbench.datasets.splits import make_split
        from brsbench.models.benchmark import load

        _, labels, _, _ = load(tiny_dir)
        sp = make_split(labels, "iid", 0)
        call = mymodels_outside.CALLS[-1]
        # the same validation set and groups as a built-in model gets
        assert call["rows"] == rec["n_train"] and call["val"] == rec["n_val"]
        assert call["groups"] == len(np.unique(labels["sim_id"][sp.train]))
    if model == "tinynet":  # the user's module, with the config's width, in the trainer
        import mymodels_outside

        from brsbench.models.benchmark import load

        n_channels = len(load(tiny_dir)[2]["channels"])
        net = mymodels_outside.TinyNet(n_channels=n_channels, n_classes=2, n_timepoints=0,
                                       width=6)
        assert rec["n_params"] == sum(p.numel() for p in net.parameters())
        assert 1 <= rec["epochs"] <= 2 and rec["torch"]["threads"] >= 1
