"""Does every model config train on the tiny dataset and predict, through the real harness?"""

import json
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_module
from hydra.utils import instantiate

from brsbench.config import register_configs
from brsbench.errors import UserError
from brsbench.models.benchmark import run
from brsbench.models.cnn import ResNet1D, WDCNN, n_parameters
from brsbench.models.training import TorchClassifier

MODELS = sorted(p.name[:-5] for p in (resources.files("brsbench.conf") / "model").iterdir()
                if p.name.endswith(".yaml"))


def _compose(overrides):
    register_configs()
    with initialize_config_module(config_module="brsbench.conf", version_base="1.3"):
        return compose(config_name="bench", overrides=["data_dir=unused", *overrides])


def test_every_model_named_in_the_issue_has_a_config():
    assert set(MODELS) >= {"wdcnn", "resnet1d", "random_forest", "svm", "knn", "gboost",
                           "logreg", "majority", "envelope_rule"}


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("task", ["detect", "size", "diagnose"])
def test_model_trains_and_predicts_on_tiny(model, task, tiny_dir, located_dir, tmp_path):
    """Every model on every task: detect and size on tiny, diagnose (four classes) on tiny
    with defects on the races too."""
    data = located_dir if task == "diagnose" else tiny_dir
    # gradient boosting grows a tree per class and iteration: fewer iterations on the larger
    # four-class set keep the test short (on two cores 200 took 20-50 s)
    fewer = ["model.estimator.max_iter=20"] if (model, task) == ("gboost", "diagnose") else []
    cfg = _compose([f"model={model}", f"task={task}", *fewer])
    est = instantiate(cfg.model.estimator, seed=0, sample_rate_hz=25600.0)
    if isinstance(est, TorchClassifier):
        est.max_steps, est.epochs, est.batch_size = 3, 2, 4
    if "target_windows" in getattr(est, "brsbench_inputs", ()):
        # an adapter has no target on a split of one dataset: refused, not trained blind (its
        # runs on split=sim2real: tests/models/test_sim2real.py, test_adaptation.py)
        with pytest.raises(UserError, match=f"split must be sim2real for model '{model}'"):
            run(model, est, data_dir=data, results_dir=str(tmp_path), task=task,
                split="iid", seed=0)
        assert not (tmp_path / task).exists()
        return
    rec = run(model, est, data_dir=data, results_dir=str(tmp_path), task=task, split="iid",
              seed=0)
    m = rec["metrics"]
    assert m["n"] == rec["n_test"] > 0 and rec["n_train"] > 0
    assert set(m["accuracy_by_snr"]) == {"inf", "0"}
    saved = json.loads((tmp_path / task / "iid" / model / "seed0.json").read_text())
    assert saved["metrics"] == json.loads(json.dumps(m)) and saved["model"] == model
    assert saved["dataset"]["dataset_hash"] == json.loads(
        (Path(data) / "manifest.json").read_text())["dataset_hash"]
    if task in ("size", "diagnose"):  # four classes each
        conf = np.array(m["confusion"])
        assert conf.shape == (4, 4) and conf.sum() == m["n"]
        assert m["accuracy"] == pytest.approx(np.trace(conf) / conf.sum())
        assert ("mae_mm" in m) == (task == "size")
    else:
        assert "auroc" in m  # NaN where the few test simulations of tiny are one class
    # every test window is written at both SNRs, so the accuracy is the mean over them
    assert m["accuracy"] == pytest.approx(np.mean(list(m["accuracy_by_snr"].values())))
    if isinstance(est, TorchClassifier):  # its weights kept beside the result
        assert (tmp_path / task / "iid" / model / "seed0.pt").exists() and rec["n_params"] > 0


def test_wdcnn_as_published():
    assert n_parameters(WDCNN(n_channels=1, n_classes=10)) == 54_510
    net = WDCNN(n_channels=2, n_classes=5)
    assert net(torch.randn(3, 2, 2048)).shape == (3, 5)
    first = net.features[0][0]
    assert (first.out_channels, first.kernel_size, first.stride, first.padding) == \
        (16, (64,), (16,), (24,))
    with pytest.raises(ValueError, match="2048"):
        WDCNN(n_timepoints=1024)
    assert ResNet1D(n_channels=2, n_classes=3)(torch.randn(2, 2, 1024)).shape == (2, 3)


def test_training_is_seeded_and_checkpoints_load_safely(tmp_path):
    rng = np.random.default_rng(0)
    x = rng.standard_normal((40, 1, 2048)).astype(np.float32)
    y = np.r_[np.zeros(20), np.ones(20)].astype(int)
    x[y == 1, 0, ::64] += 5.0  # a learnable difference
    kw = dict(module="wdcnn", epochs=3, batch_size=8, seed=3, device="cpu")
    a = TorchClassifier(**kw, checkpoint_path=str(tmp_path / "a.pt")).fit(x[:30], y[:30],
                                                                           x[30:], y[30:])
    b = TorchClassifier(**kw).fit(x[:30], y[:30], x[30:], y[30:])
    np.testing.assert_array_equal(a.predict_proba(x), b.predict_proba(x))
    state = torch.load(tmp_path / "a.pt", weights_only=True)
    assert set(state) == set(a.net_.state_dict())
    assert a.n_params_ == 54_510 - 10 * 101 + 2 * 101  # two classes instead of ten
    assert 1 <= a.epochs_run_ <= 3 and a.train_windows_per_second_ > 0
