"""The feature cache: features computed once per dataset content and feature stage, read back
by later runs (other models, seeds, processes) with the same results."""

import numpy as np
from sklearn.dummy import DummyClassifier

from brsbench.models import benchmark
from brsbench.models.classical import make_logreg, make_random_forest
from brsbench.models.leaderboard import build


def test_a_second_run_reads_the_features_and_gives_the_same_results(tiny_dir, tmp_path,
                                                                     monkeypatch):
    monkeypatch.setattr(benchmark, "_FEATURES", {})  # no earlier test's features in memory
    cache = tmp_path / "cache"
    a = benchmark.run("logreg", make_logreg(), data_dir=tiny_dir, results_dir=str(tmp_path / "a"),
                      task="detect", split="iid", seed=0, feature_cache=str(cache))
    files = list(cache.glob("*.npz"))
    assert len(files) == 1
    # a fresh process: nothing in memory; computing again would fail
    monkeypatch.setattr(benchmark, "_FEATURES", {})
    monkeypatch.setattr(benchmark, "_compute_features",
                        lambda *a, **k: (_ for _ in ()).throw(AssertionError("recomputed")))
    b = benchmark.run("logreg", make_logreg(), data_dir=tiny_dir, results_dir=str(tmp_path / "b"),
                      task="detect", split="iid", seed=0, feature_cache=str(cache))
    assert a["metrics"] == b["metrics"]
    # another model on the same feature stage shares the file
    benchmark.run("rf", make_random_forest(n_estimators=10), data_dir=tiny_dir,
                  results_dir=str(tmp_path / "c"), task="size", split="iid", seed=1,
                  feature_cache=str(cache))
    assert len(list(cache.glob("*.npz"))) == 1


def test_a_record_times_its_stages_and_the_features_it_computed(tiny_dir, tmp_path,
                                                                 monkeypatch):
    import csv

    from brsbench.models.record import PHASES, ResultRecord

    monkeypatch.setattr(benchmark, "_FEATURES", {})
    cache = str(tmp_path / "cache")
    a = benchmark.run("logreg", make_logreg(), data_dir=tiny_dir, results_dir=str(tmp_path / "r"),
                      task="detect", split="iid", seed=0, feature_cache=cache)
    monkeypatch.setattr(benchmark, "_FEATURES", {})  # a later process: the cache is read
    b = benchmark.run("logreg", make_logreg(), data_dir=tiny_dir, results_dir=str(tmp_path / "r"),
                      task="detect", split="iid", seed=1, feature_cache=cache)
    for t in (a["timing"], b["timing"]):
        assert set(t) == set(PHASES) and all(v >= 0 for v in t.values())
        # the stages lie within the run
        assert sum(v for k, v in t.items() if k != "total_s") <= t["total_s"] + 1e-3
        assert t["fit_s"] > 0 and t["evaluate_s"] > 0 and t["sim2real_s"] == 0.0
    assert a["timing"]["features_s"] > 0 and b["timing"]["features_s"] == 0.0
    # the record still states what a user training logreg alone would pay for its features
    # (their measured cost per window, for every training window; not a comparison of two
    # clocks, which a busy machine can turn round)
    assert b["feature_seconds_per_window"] > 0
    assert b["train_seconds"] >= b["feature_seconds_per_window"] * b["n_train"]
    build(str(tmp_path / "r"), plots=False)
    with open(tmp_path / "r" / "runs.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert float(rows[0]["wall_features_s"]) > 0 and float(rows[1]["wall_features_s"]) == 0
    # a record's timing is checked on reading, by name
    for bad, what in (({"fit_s": -1.0}, "timing.fit_s"), ({"lunch_s": 1.0}, "timing.lunch_s"),
                      ("fast", "timing must be a mapping")):
        rec = dict(a, timing=bad)
        try:
            ResultRecord.from_dict(rec, "r.json")
        except Exception as err:  # noqa: BLE001 - the message is what is checked
            assert what in str(err), err
        else:
            raise AssertionError(f"timing={bad!r} was accepted")


def test_the_key_follows_the_content_and_the_stage(tiny_dir, tmp_path):
    from tinyset import tiny

    other = tmp_path / "other"
    tiny(other, seed=5)  # the same config but another seed: other content
    step = make_logreg().steps[0][1]
    k1 = benchmark.feature_key(tiny_dir, step, "none")
    assert k1 == benchmark.feature_key(tiny_dir, make_logreg().steps[0][1], "none")
    assert k1 != benchmark.feature_key(str(other), step, "none")
    assert k1 != benchmark.feature_key(tiny_dir, step, "recording")
    assert k1 != benchmark.feature_key(tiny_dir, make_logreg(sample_rate_hz=12800.0).steps[0][1],
                                       "none")
    assert len(k1) == 24


def test_a_training_subsample_is_recorded_and_leaves_the_test_set_alone(tiny_dir, tmp_path):
    full = benchmark.run("logreg", make_logreg(), data_dir=tiny_dir,
                         results_dir=str(tmp_path / "a"), task="detect", split="iid", seed=0)
    sub = benchmark.run("logreg", make_logreg(), data_dir=tiny_dir,
                        results_dir=str(tmp_path / "b"), task="detect", split="iid", seed=0,
                        max_train_windows=5)
    assert sub["n_train"] == 5 and sub["train_subsample"] == {"of": full["n_train"], "kept": 5}
    assert sub["test_rows_hash"] == full["test_rows_hash"] and full["train_subsample"] is None
    md, _, _ = build(str(tmp_path / "b"), plots=False)  # the board says so
    assert f"| 5 of {full['n_train']:,} |" in md
    assert f"| {full['n_train']:,} |" in build(str(tmp_path / "a"), plots=False)[0]


class _SeesValidation(DummyClassifier):
    """A majority classifier that keeps what its fit was given as validation data."""

    brsbench_inputs = frozenset({"validation"})

    def fit(self, X, y, X_val=None, y_val=None):
        self.val_rows_ = None if X_val is None else len(X_val)
        self.val_classes_ = None if y_val is None else set(np.unique(y_val).tolist())
        return super().fit(X.reshape(len(X), -1)[:, :1], y)

    def predict_proba(self, X):
        return super().predict_proba(X.reshape(len(X), -1)[:, :1])


def test_a_validation_subsample_reaches_fit_and_is_recorded(tiny_dir, tmp_path):
    full_est, sub_est = _SeesValidation(), _SeesValidation()
    full = benchmark.run("spy", full_est, data_dir=tiny_dir, results_dir=str(tmp_path / "a"),
                         task="detect", split="iid", seed=0)
    sub = benchmark.run("spy", sub_est, data_dir=tiny_dir, results_dir=str(tmp_path / "b"),
                        task="detect", split="iid", seed=0, max_val_windows=2)
    assert full_est.val_rows_ == full["n_val"] > 2 and full["val_subsample"] is None
    assert sub_est.val_rows_ == sub["n_val"] == 2
    assert sub["val_subsample"] == {"of": full["n_val"], "kept": 2}
    assert sub["n_train"] == full["n_train"] and sub["test_rows_hash"] == full["test_rows_hash"]
