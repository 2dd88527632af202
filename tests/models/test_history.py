"""split=sim2real on a training set built on the target's healthy history, or with a history
named on the real set (``split.history_recordings``): no history window is ever a test window,
the one-class controls are fitted on the history alone, and a named history (held out of
training) sets each model's ``history`` threshold on its windows alone."""

import os

import numpy as np
import pytest
from sklearn.base import BaseEstimator, ClassifierMixin

from brsbench.datasets import write_dataset
from brsbench.errors import UserError
from brsbench.models import benchmark
from brsbench.models import history as H
from brsbench.models.data import load
from brsbench.models.leaderboard import build
from brsbench.models.sim2real import apply_offsets, history_offsets
from tinyset import real_recordings

RIG = dict(name="hist", duration_s=0.35, settle_s=0.05, sample_rate_hz=12000.0, window=2048,
           channels=["acc_y4"], progress=False, rotor=dict(front_bearing="6205",
                                                            rear_bearing="6205"),
           sweep=dict(speed_rpm=[1800.0], defect_mm=[0.0, 0.3], clearance_um=[1.0],
                      replicates=3), shard={"count": 1})
LEVELS = [("healthy", 1.0), ("ball", 1.0), ("outer_race", 1.0)]


@pytest.fixture(scope="module")
def track(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("hist_track")
    real = real_recordings(tmp, LEVELS)
    out = tmp / "hist"
    write_dataset(out_dir=str(out), background_dir=real, **RIG)
    return dict(tmp=tmp, real=real, synth=str(out))


class Spy(ClassifierMixin, BaseEstimator):
    """Records what it is fitted on and asked about; predicts the last class."""

    brsbench_inputs = frozenset({"validation", "target_windows"})
    fitted: list = []
    asked: list = []
    fit_kwargs: list = []

    def fit(self, X, y, X_val=None, y_val=None, X_target=None):
        Spy.fitted.append(np.asarray(X))
        Spy.fit_kwargs.append({"X_target": X_target})
        if X_val is not None:
            Spy.fitted.append(np.asarray(X_val))
        self.classes_ = np.unique(y)
        return self

    def predict_proba(self, X):
        Spy.asked.append(np.asarray(X))
        return np.tile(np.eye(len(self.classes_))[-1], (len(X), 1))


def _run(track, tmp_path, task="detect", model=None, **kw):
    return benchmark.run("spy", model or Spy(), data_dir=track["synth"],
                         results_dir=str(tmp_path / "r"), task=task, split="sim2real", seed=0,
                         split_kwargs={"test_dir": track["real"], "fractions": (0.8, 0.2, 0.0)},
                         **kw)


def _real(track):
    x, labels, _, _ = load(track["real"])
    return x, labels


def _same_rows(a, b):
    """Whether any window of ``a`` equals any window of ``b``."""
    fa = a.reshape(len(a), -1)
    fb = b.reshape(len(b), -1)
    return any((np.abs(fb - row).max(axis=1) == 0).any() for row in fa)


def test_no_history_window_is_ever_a_test_window(track, tmp_path):
    Spy.fitted.clear()
    Spy.asked.clear()
    Spy.fit_kwargs.clear()
    rec = _run(track, tmp_path)
    x, labels = _real(track)
    hist = H.history_mask(load(track["synth"])[3]["background"], labels)
    assert hist.sum() == 4 and set(labels["window_index"][hist]) == {0, 1, 2, 3}
    # the first windows it is asked about are the test set's (the later ones, its synthetic
    # validation windows, for the validation score a user reads: their healthy rows are
    # history windows, as the training set's are)
    asked = Spy.asked[0]
    assert sum(len(a) for a in Spy.asked[1:]) == rec["n_val"]
    # 4 later healthy windows and the 8 ball windows; the outer race left out, the history
    # dropped, both counted
    assert len(asked) == rec["n_test"] == 12
    assert rec["n_test_excluded"] == 8 + 4
    assert rec["sim2real"]["history"]["test_windows_dropped"] == 4
    assert not _same_rows(asked, x[hist])  # no history window was scored
    assert not _same_rows(Spy.fit_kwargs[0]["X_target"], x[hist])  # nor adapted to
    # the per-window predictions name the test rows: none of them a history window
    import pandas as pd
    pred = pd.read_parquet(str(tmp_path / "r/detect/sim2real/spy/seed0.predictions.parquet"))
    healthy = pred[pred.y_true == 0]
    assert sorted(healthy.window_index) == [4, 5, 6, 7]


def test_the_track_trains_on_no_test_window_and_no_real_label(track, tmp_path):
    Spy.fitted.clear()
    Spy.asked.clear()
    Spy.fit_kwargs.clear()
    rec = _run(track, tmp_path)
    x, labels = _real(track)
    hist = H.history_mask(load(track["synth"])[3]["background"], labels)
    fitted = np.concatenate(Spy.fitted)
    # the model, then its copy adapted to the validation windows (split.validate_adapted),
    # each on the same training and validation windows
    assert len(fitted) == 2 * (rec["n_train"] + rec["n_val"]) > 0
    assert not _same_rows(fitted, x[~hist])  # training sees history windows only
    assert rec["sim2real"]["validation"]["adapted"] is True
    copy_target = Spy.fit_kwargs[1]["X_target"]
    assert len(copy_target) == rec["n_val"] and not _same_rows(copy_target, x)
    # the training labels are the simulations', never the real set's: the training set's
    # label columns hold no real condition
    _, lt, _, _ = load(track["synth"])
    assert "condition" not in lt


def test_another_import_of_the_history_is_refused(track, tmp_path):
    from brsbench.datasets.importer import import_recordings

    tmp = track["tmp"]
    other = tmp / "real_again"
    import_recordings(source="files", src_dir=str(tmp), table=str(tmp / "real.csv"),
                      out_dir=str(other), channel="acc_y4", window=2048, progress=False,
                      name="again")
    with pytest.raises(UserError, match="split.test_dir.*history's source file"):
        benchmark.run("spy", Spy(), data_dir=track["synth"], results_dir=str(tmp_path / "r"),
                      task="detect", split="sim2real", seed=0,
                      split_kwargs={"test_dir": str(other), "fractions": (0.8, 0.2, 0.0)})


def test_one_class_controls_are_fitted_on_the_history_alone(track, tmp_path, monkeypatch):
    seen = []
    fit = H.OneClassControls.fit

    def spy(self, X, freqs):
        seen.append(np.asarray(X))
        return fit(self, X, freqs)

    monkeypatch.setattr(H.OneClassControls, "fit", spy)
    rec = _run(track, tmp_path)
    x, labels = _real(track)
    hist = H.history_mask(load(track["synth"])[3]["background"], labels)
    [got] = seen
    assert np.array_equal(got, x[hist])
    controls = rec["sim2real"]["controls"]
    assert set(H.ONE_CLASS) <= set(controls)
    first = {k: controls[k]["threshold"] for k in H.ONE_CLASS}
    for k in H.ONE_CLASS:
        assert 0.0 <= controls[k]["balanced_accuracy"] <= 1.0 and "auroc" in controls[k]
    # the test labels turned round: the scores move, the thresholds do not
    real_class_of = benchmark.class_of
    monkeypatch.setattr(benchmark, "class_of",
                        lambda *a: np.where(real_class_of(*a) >= 0, 1 - real_class_of(*a), -1))
    rec2 = _run(track, tmp_path)
    assert {k: rec2["sim2real"]["controls"][k]["threshold"] for k in H.ONE_CLASS} == first


def test_the_alarms_sit_at_the_historys_99th_percentile():
    rng = np.random.default_rng(0)
    levels = np.exp(rng.uniform(-1.0, 1.0, 300))
    x = (rng.standard_normal((300, 1, 512)) * levels[:, None, None]).astype(np.float32)
    freqs = np.tile([30.0, 12.0, 70.0, 107.0], (300, 1))
    c = H.OneClassControls(12000.0).fit(x, freqs)
    rms = np.log(np.sqrt(np.mean(x.astype(np.float64) ** 2, axis=2)))[:, 0]
    assert c.thresholds_["history_rms"] == pytest.approx(np.percentile(rms, 99.0), rel=1e-6)
    from scipy.stats import kurtosis

    kurt = np.log(kurtosis(x.astype(np.float64), axis=2, fisher=False))[:, 0]  # 3 for Gaussian
    assert c.thresholds_["history_kurtosis"] == pytest.approx(np.percentile(kurt, 99.0),
                                                              rel=1e-5)
    # the forest's threshold: its anomaly score's 99th percentile on the history itself
    s_if = -c.forest_.score_samples(c._features(x, freqs))
    assert c.thresholds_["history_iforest"] == pytest.approx(np.percentile(s_if, 99.0), rel=1e-9)
    s = c.score(x, freqs)
    for k in H.ONE_CLASS:
        assert (s[k] > c.thresholds_[k]).mean() <= 0.011 + 1e-9
    # a window far louder than any of the history alarms on RMS
    loud = x[:1] * 100.0
    assert c.score(loud, freqs[:1])["history_rms"][0] > c.thresholds_["history_rms"]


def test_size_and_diagnose_say_the_one_class_controls_cannot_answer(track, tmp_path):
    rec = _run(track, tmp_path, task="size")
    assert not set(H.ONE_CLASS) & set(rec["sim2real"]["controls"])
    assert rec["sim2real"]["history"]["one_class"] == H.CANNOT_ANSWER
    assert rec["sim2real"]["history"]["test_windows_dropped"] == 4


def test_the_board_shows_the_one_class_controls_as_control_rows(track, tmp_path):
    from brsbench.models.leaderboard import ONE_CLASS, build

    for task in ("detect", "size"):
        _run(track, tmp_path, task=task)
    md, rows, _ = build(str(tmp_path / "r"), plots=False)
    detect = md.split("## detect / sim2real")[1].split("## ")[0]
    for what in ONE_CLASS.values():
        assert f"| control | {what} (one-class) |" in detect
    assert "4 history windows were dropped from the test set" in detect
    size = md.split("## size / sim2real")[1]
    assert "answer the detect task only" in size and "(one-class) |" not in size
    [row] = [r for r in rows if r["task"] == "detect"]
    assert 0.0 <= row["control_history_rms"] <= 1.0


@pytest.mark.parametrize("key, value", [("recordings", "all"), ("fraction", 2.0),
                                        ("path", None), ("recordings", [{"recording": "97"}])])
def test_a_damaged_background_record_is_refused_by_name(track, key, value):
    """The background record of a training set's manifest is read only once it has the
    shape the generator writes: an edited one is refused, naming the key."""
    from brsbench.errors import UserError

    manifest = load(track["synth"])[3]
    good = H.background_of(manifest)
    assert good is not None and good["recordings"]
    bad = dict(manifest, background={**manifest["background"], key: value})
    with pytest.raises(UserError, match=f"background.{key}"):
        H.background_of(bad)
    assert H.background_of({"name": "plain"}) is None


# ---- a history named on the real set (split.history_recordings) -------------------------

@pytest.fixture(scope="module")
def plain(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("split_hist")
    real = real_recordings(tmp, LEVELS)
    out = tmp / "synth"
    write_dataset(out_dir=str(out), **{**RIG, "name": "plain"})
    _, labels, _, _ = load(real)
    healthy = int(np.unique(labels["recording"][labels["condition"] == "healthy"])[0])
    return dict(tmp=tmp, real=real, synth=str(out), healthy=healthy)


def _run_named(plain, tmp_path, model=None, task="detect", **split):
    return benchmark.run("spy", model or Spy(), data_dir=plain["synth"],
                         results_dir=str(tmp_path / "r"), task=task, split="sim2real", seed=0,
                         split_kwargs={"test_dir": plain["real"], "fractions": (0.8, 0.2, 0.0),
                                       "history_recordings": [plain["healthy"]], **split})


def test_a_named_history_is_held_out_of_training_and_testing(plain, tmp_path):
    Spy.fitted.clear()
    Spy.asked.clear()
    Spy.fit_kwargs.clear()
    rec = _run_named(plain, tmp_path, history_fraction=0.5)
    x, labels = load(plain["real"])[:2]
    bg = H.split_history(plain["real"], [plain["healthy"]], 0.5, labels, {}, "c")
    hist = H.history_mask(bg, labels)
    assert hist.sum() == 4 and set(labels["window_index"][hist]) == {0, 1, 2, 3}
    assert (labels["recording"][hist] == plain["healthy"]).all()
    test = Spy.asked[0]
    assert len(test) == rec["n_test"] == 4 + 8  # the later healthy half and the ball windows
    assert rec["n_test_excluded"] == 8 + 4  # the outer race left out, the history dropped
    assert not _same_rows(test, x[hist])  # no history window is a test window
    assert not _same_rows(Spy.fit_kwargs[0]["X_target"], x[hist])  # nor adapted to
    assert not _same_rows(np.concatenate(Spy.fitted), x)  # training saw no real window
    # the history was asked about once more than validation and test: for its threshold
    assert any(len(a) == 4 and _same_rows(a, x[hist]) for a in Spy.asked[1:])
    h = rec["sim2real"]["history"]
    assert h["named_by"] == "split.history_recordings"
    assert h["recordings"] == [plain["healthy"]] and h["test_windows_dropped"] == 4
    corr = rec["sim2real"]["corrected"]["history"]
    assert corr["history_windows"] == 4 and corr["percentile"] == H.PERCENTILE
    assert corr["history_called_healthy"] >= 0.75  # 99 % of 4 windows: 3 at least
    for name in ("rms", "kurtosis"):  # the controls corrected alike, on their own scores
        assert "history" in rec["sim2real"]["controls_corrected"][name]
    assert set(H.ONE_CLASS) <= set(rec["sim2real"]["controls"])  # fitted on the history
    # the history's AUROC is read against the machine's windows that no label chose: the
    # import less the history, the outer race the task leaves out among them
    assert corr["auroc_windows"] == len(x) - 4 == rec["sim2real"]["n_target"] == 20
    assert any(len(a) == 20 and not _same_rows(a, x[hist]) for a in Spy.asked)
    assert 0.0 <= corr["auroc_against_target"] <= 1.0


def test_the_history_threshold_reads_no_test_label(plain, tmp_path, monkeypatch):
    rec = _run_named(plain, tmp_path)
    real_class_of = benchmark.class_of
    monkeypatch.setattr(benchmark, "class_of",
                        lambda *a: np.where(real_class_of(*a) >= 0, 1 - real_class_of(*a), -1))
    rec2 = _run_named(plain, tmp_path)
    for r in (rec, rec2):
        assert r["sim2real"]["history"]["test_windows_dropped"] == 4
    a, b = (r["sim2real"]["corrected"]["history"] for r in (rec, rec2))
    assert a["offsets"] == b["offsets"]  # the history's windows alone set it
    ctl = [r["sim2real"]["controls_corrected"]["kurtosis"]["history"]["offsets"]
           for r in (rec, rec2)]
    assert ctl[0] == ctl[1]
    assert a["auroc_against_target"] == b["auroc_against_target"]
    # nor does the history's AUROC read which windows the task poses: with the race fault
    # posed as a fault too (the test set grows by its windows), it reads the same windows
    monkeypatch.setattr(benchmark, "class_of",
                        lambda *a: np.where(real_class_of(*a) >= 0, real_class_of(*a), 1))
    rec3 = _run_named(plain, tmp_path)
    assert rec3["n_test"] > rec["n_test"]
    c = rec3["sim2real"]["corrected"]["history"]
    assert (c["auroc_against_target"], c["auroc_windows"]) == (
        a["auroc_against_target"], a["auroc_windows"])


def test_the_history_offset_is_the_historys_percentile_of_the_fault_score():
    """Two classes: the alarm threshold on the log-odds at the history's 99th percentile;
    more: the healthy offset alone moves, the faults keep their order among themselves."""
    rng = np.random.default_rng(0)
    p1 = rng.uniform(0.05, 0.95, 500)
    ph = np.stack([1 - p1, p1], 1)
    b = history_offsets(ph, 0, 99.0)
    logodds = np.log(p1) - np.log(1 - p1)
    assert b[1] == 0 and b[0] == pytest.approx(np.percentile(logodds, 99.0), abs=1e-8)
    called = np.argmax(apply_offsets(ph, b), axis=1) == 0
    assert called.mean() == pytest.approx(0.99, abs=0.003)
    p = rng.dirichlet(np.ones(4), 300)
    b4 = history_offsets(p, 0, 95.0)
    assert np.all(b4[1:] == 0)
    assert np.mean(np.argmax(apply_offsets(p, b4), axis=1) == 0) == pytest.approx(0.95, abs=0.01)
    faults = np.argmax(p, axis=1) != 0
    moved = np.argmax(apply_offsets(p, b4), axis=1)
    keep = moved != 0
    assert np.array_equal(moved[keep & faults], np.argmax(p, axis=1)[keep & faults])


def test_a_history_is_refused_by_its_key(plain, tmp_path):
    labels = load(plain["real"])[1]
    present = sorted(set(labels["recording"].tolist()))
    for named, frac, match in (([999], 0.5, r"split.history_recordings.*recording 999 is not"),
                               ([], 0.5, r"split.history_recordings.*distinct"),
                               ([plain["healthy"]] * 2, 0.5, "distinct"),
                               (["a"], 0.5, "recording numbers"),
                               ([plain["healthy"]], 0.0, r"split.history_fraction.*\(0, 1\)"),
                               ([plain["healthy"]], 1.0, r"split.history_fraction"),
                               ([plain["healthy"]], 0.1, r"history_fraction.*at least 0.125")):
        with pytest.raises(UserError, match=match):
            _run_named(plain, tmp_path, history_recordings=named, history_fraction=frac)
    assert plain["healthy"] in present
    from brsbench.models.classical import make_majority

    with pytest.raises(UserError, match="split.history_recordings.*set only with "
                                        "split=sim2real"):
        benchmark.run("majority", make_majority(), data_dir=plain["synth"],
                      results_dir=str(tmp_path / "r"),
                      task="detect", split="iid", seed=0,
                      split_kwargs={"history_recordings": [plain["healthy"]]})


def test_a_training_set_on_a_history_refuses_a_second_one(tmp_path):
    real = real_recordings(tmp_path, LEVELS)
    out = tmp_path / "bg"
    write_dataset(out_dir=str(out), background_dir=real, **RIG)
    with pytest.raises(UserError, match="split.history_recordings.*names its history"):
        benchmark.run("spy", Spy(), data_dir=str(out), results_dir=str(tmp_path / "r"),
                      task="detect", split="sim2real", seed=0,
                      split_kwargs={"test_dir": real, "fractions": (0.8, 0.2, 0.0),
                                    "history_recordings": [0]})


def test_the_board_shows_the_history_threshold_only_where_a_run_has_it(plain, tmp_path):
    from brsbench.models.classical import make_envelope_lines

    _run_named(plain, tmp_path / "h", model=make_envelope_lines(sample_rate_hz=12000.0))
    md, _, _ = build(str(tmp_path / "h" / "r"), plots=False)
    assert "corrected: history threshold" in md
    assert "held out of training and testing: its 4 windows" in md
    assert "(one-class)" in md
    head = next(line for line in md.splitlines() if line.startswith("| rank | model"))
    row = next(line for line in md.splitlines() if line.startswith("| 1 |"))
    one = next(line for line in md.splitlines() if "(one-class)" in line)
    assert head.count("|") == row.count("|") == one.count("|")
    benchmark.run("plain", make_envelope_lines(sample_rate_hz=12000.0),
                  data_dir=plain["synth"], results_dir=str(tmp_path / "p"), task="detect",
                  split="sim2real", seed=0,
                  split_kwargs={"test_dir": plain["real"], "fractions": (0.8, 0.2, 0.0)})
    md, _, _ = build(str(tmp_path / "p"), plots=False)
    assert "history threshold" not in md and "corrected: EM prior" in md


def test_a_history_the_task_cannot_use_is_refused_before_training(plain, tmp_path):
    """A named recording the task leaves out (a race fault, for detect), a task without a
    healthy class, and a history fraction without recordings: each refused by its key before
    anything is trained or written."""
    labels = load(plain["real"])[1]
    race = int(np.unique(labels["recording"][labels["condition"] == "outer_race"])[0])
    ball = int(np.unique(labels["recording"][labels["condition"] == "ball"])[0])
    Spy.fitted.clear()
    # a recording the import itself calls faulty is no healthy history, for any task
    for rec, task in ((race, "detect"), (ball, "detect")):
        cond = str(labels["condition"][labels["recording"] == rec][0])
        with pytest.raises(UserError, match=rf"split.history_recordings.*recording {rec} is "
                                            rf"imported as {cond}"):
            _run_named(plain, tmp_path, history_recordings=[rec], task=task)
    assert not Spy.fitted
    with pytest.raises(UserError, match=r"split.history_fraction.*set only with "
                                        r"split.history_recordings"):
        benchmark.run("spy", Spy(), data_dir=plain["synth"], results_dir=str(tmp_path / "f"),
                      task="detect", split="sim2real", seed=0,
                      split_kwargs={"test_dir": plain["real"], "fractions": (0.8, 0.2, 0.0),
                                    "history_fraction": 0.3})
    sized = tmp_path / "sized"
    write_dataset(out_dir=str(sized), **{**RIG, "name": "sized", "sweep": dict(
        RIG["sweep"], defect_mm=[0.3, 0.5])})
    Spy.fitted.clear()
    with pytest.raises(UserError, match=r"split.history_recordings.*without a healthy class"):
        benchmark.run("spy", Spy(), data_dir=str(sized), results_dir=str(tmp_path / "s"),
                      task="size", split="sim2real", seed=0,
                      split_kwargs={"test_dir": plain["real"], "fractions": (0.8, 0.2, 0.0),
                                    "history_recordings": [plain["healthy"]]})
    assert not (tmp_path / "s").exists() or not list((tmp_path / "s").rglob("seed*.json"))


def test_a_history_of_unknown_condition_is_refused_by_what_the_run_tests(plain, tmp_path):
    """The bench tests only recordings whose condition the import's table gives: a recording
    imported as unknown, named as the history, is refused with that reason and the fix (mark
    it healthy in the table), not as a race fault."""
    import pandas as pd

    from brsbench.datasets.importer import import_recordings

    rng = np.random.default_rng(5)
    rows = []
    for i, (cond, mm) in enumerate((("healthy", 0.0), ("ball", 0.3), ("unknown", ""))):
        np.savez(tmp_path / f"u{i}.npz", acc=rng.standard_normal(8 * 2048))
        rows.append(dict(path=f"u{i}.npz", variable="acc", sample_rate_hz=12000.0, rpm=1800,
                         bearing="6205", condition=cond, defect_mm=mm))
    pd.DataFrame(rows).to_csv(tmp_path / "u.csv", index=False)
    import_recordings(source="files", src_dir=str(tmp_path), table=str(tmp_path / "u.csv"),
                      out_dir=str(tmp_path / "u"), channel="acc_y4", window=2048,
                      sample_rate_hz=12000.0, progress=False)
    Spy.fitted.clear()
    with pytest.raises(UserError, match=r"split.history_recordings.*recording 2 is of unknown "
                                        r"condition in the import.*mark it healthy there"):
        _run_named({**plain, "real": str(tmp_path / "u")}, tmp_path, history_recordings=[2])
    assert not Spy.fitted


def test_a_board_of_two_histories_is_refused(plain, tmp_path):
    """Runs that held out the history and runs that did not were scored on different
    windows: one board refuses them, naming both."""
    from brsbench.models.classical import make_envelope_lines
    from brsbench.models.leaderboard import MixedDatasetsError

    _run_named(plain, tmp_path, model=make_envelope_lines(sample_rate_hz=12000.0))
    benchmark.run("plain", make_envelope_lines(sample_rate_hz=12000.0),
                  data_dir=plain["synth"], results_dir=str(tmp_path / "r"), task="detect",
                  split="sim2real", seed=0,
                  split_kwargs={"test_dir": plain["real"], "fractions": (0.8, 0.2, 0.0)})
    with pytest.raises(MixedDatasetsError, match=r"2 different healthy histories.*no history"):
        build(str(tmp_path / "r"), plots=False)


def test_a_history_the_import_calls_faulty_is_refused_whatever_reads_it():
    """The one check under the bench's split.history_recordings and brsbench-predict's
    history_recordings alike (``split_history``): healthy and unknown recordings may be a
    history; ball, inner- and outer-race ones are refused by the key, naming the condition."""
    labels = {"recording": np.repeat([1, 2, 3, 4, 5], 4), "window_index": np.tile(range(4), 5),
              "condition": np.repeat(["healthy", "unknown", "ball", "inner_race",
                                      "outer_race"], 4)}
    bg = H.split_history("d", [1, 2], 0.5, labels, {"sources": []}, "c", prefix="")
    assert [r["history_windows"] for r in bg["recordings"]] == [[0, 1], [0, 1]]
    for rec, cond in ((3, "ball"), (4, "inner_race"), (5, "outer_race")):
        with pytest.raises(UserError, match=rf"^history_recordings.*recording {rec} is imported "
                                            rf"as {cond}"):
            H.split_history("d", [1, rec], 0.5, labels, {"sources": []}, "c", prefix="")


def test_predict_leaves_out_the_windows_a_model_trained_on(track, tmp_path):
    """A model trained with background_dir=<an import> is applied to that import: the history
    windows it trained on are predicted, marked ``training_background`` and left out of the
    votes and the score; the record's description says which they were."""
    import json

    from brsbench.models.classical import make_logreg
    from brsbench.models.persist import predict_dataset

    rec = _run(track, tmp_path, model=make_logreg(sample_rate_hz=12000.0), save_model=True)
    desc = json.load(open(os.path.join(rec["model_dir"], "model.json")))
    bg = load(track["synth"])[3]["background"]
    assert desc["trained_on"]["background"]["content_hash"] == bg["content_hash"]
    cols, summary = predict_dataset(rec["model_dir"], track["real"])
    x, labels = _real(track)
    want = H.history_mask(bg, labels)
    assert want.any() and np.array_equal(cols["training_background"], want)
    assert summary["training_background_windows"] == int(want.sum())
    posed = np.asarray(labels["condition"]).astype(str) != "outer_race"  # detect's windows
    assert summary["windows_scored"] == int((posed & ~want).sum())
    counted = sum(r["windows"] for r in summary["recordings"])
    assert counted == int((~want).sum())
    # the score is the bench's own on the same windows (the test set drops them too)
    assert summary["balanced_accuracy"] == pytest.approx(rec["metrics"]["balanced_accuracy"])


def test_a_history_leaves_no_other_reading_of_its_file_in_the_test_set():
    """Two recordings of one file (two channels of it) are one stretch of time: naming one
    as history while the other stays tested is refused, naming both is not."""
    labels = {"recording": np.repeat([1, 2, 3], 4), "window_index": np.tile(range(4), 3),
              "condition": np.repeat(["healthy", "healthy", "healthy"], 4)}
    manifest = {"sources": [{"recording": 1, "sha256": "aa"}, {"recording": 2, "sha256": "aa"},
                            {"recording": 3, "sha256": "bb"}]}
    with pytest.raises(UserError, match=r"recording 2 is another reading of recording 1's "
                                        r"file.*name both \(\[1, 2\]\)"):
        H.split_history("d", [1], 0.5, labels, manifest, "c", prefix="")
    both = H.split_history("d", [1, 2], 0.5, labels, manifest, "c", prefix="")
    assert [r["recording"] for r in both["recordings"]] == [1, 2]
    assert H.split_history("d", [3], 0.5, labels, manifest, "c", prefix="")["recordings"]


def test_another_import_of_the_background_leaves_the_same_windows_out(track, tmp_path):
    """The background's files imported again, in another order (other recording numbers):
    the windows the model trained on are found by file and window index all the same; and a
    history named for such a model is refused, its training set standing on one already."""
    import pandas as pd

    from brsbench.datasets.importer import import_recordings
    from brsbench.models.classical import make_logreg
    from brsbench.models.persist import predict_dataset

    rec = _run(track, tmp_path, model=make_logreg(sample_rate_hz=12000.0), save_model=True)
    table = pd.read_csv(os.path.join(track["tmp"], "real.csv"))
    table.iloc[::-1].to_csv(tmp_path / "again.csv", index=False)
    again = tmp_path / "again"
    import_recordings(source="files", src_dir=str(track["tmp"]), table=str(tmp_path / "again.csv"),
                      out_dir=str(again), channel="acc_y4", window=2048, progress=False)
    cols, summary = predict_dataset(rec["model_dir"], str(again))
    _, labels_a, _, man_a = load(str(again))
    bg = load(track["synth"])[3]["background"]
    healthy_sha = {r["sha256"] for r in bg["recordings"]}
    sha = {s["recording"]: s["sha256"] for s in man_a["sources"]}
    want = np.array([sha[int(r)] in healthy_sha and int(w) in bg["recordings"][0]["history_windows"]
                     for r, w in zip(labels_a["recording"], labels_a["window_index"])])
    assert want.any() and np.array_equal(cols["training_background"], want)
    assert summary["training_background_files"] == ["real0.npz"]
    with pytest.raises(UserError, match=r"history_recordings.*unset for a model trained on"):
        predict_dataset(rec["model_dir"], str(again), history_recordings=[2])


def test_a_validation_too_small_for_the_validating_copy_is_refused_before_any_fit(plain,
                                                                                  tmp_path):
    """Two validation windows hold no two first halves to adapt a validating copy to: the
    run is refused by the key, with the fix, before the model is fitted or anything is
    written (no record, predictions, checkpoint or model folder)."""
    Spy.fitted.clear()
    with pytest.raises(UserError, match=r"split.validate_adapted must be false for this "
                                        r"validation set.*split.target_part=first_half "
                                        r"adapts the copy that validates model 'spy' to 1 of "
                                        r"the 2 validation windows"):
        benchmark.run("spy", Spy(), data_dir=plain["synth"], results_dir=str(tmp_path / "r"),
                      task="detect", split="sim2real", seed=0, save_model=True,
                      split_kwargs={"test_dir": plain["real"], "fractions": (0.8, 0.2, 0.0),
                                    "history_recordings": [plain["healthy"]],
                                    "history_fraction": 0.5, "target_part": "first_half"})
    assert Spy.fitted == [] and not os.path.exists(tmp_path / "r")


def test_first_half_is_taken_of_what_the_history_leaves_and_of_every_condition(plain,
                                                                                tmp_path):
    """``split.target_part=first_half`` with a named history: an adapter sees the first half
    of what the history leaves of each recording, the recordings the task does not score (the
    outer race on detect) too, never a history window; the run scores the rest of the scored
    recordings."""
    Spy.fit_kwargs.clear()
    Spy.asked.clear()
    # two validation windows here: too few for a copy validated on first halves (refused
    # with the fix, tests/models/test_coral.py), so validated as the real-adapted model
    rec = _run_named(plain, tmp_path, history_fraction=0.5, target_part="first_half",
                     validate_adapted=False)
    x, labels = load(plain["real"])[:2]
    bg = H.split_history(plain["real"], [plain["healthy"]], 0.5, labels, {}, "c")
    hist = H.history_mask(bg, labels)
    left = np.flatnonzero(~hist)
    first = np.zeros(len(hist), dtype=bool)
    first[left[benchmark.first_half({k: labels[k][left]
                                     for k in ("sim_id", "window_index")})]] = True
    target = Spy.fit_kwargs[0]["X_target"]
    np.testing.assert_array_equal(target, benchmark.inputs(plain["real"], "none")[first])
    # 8 windows a recording: the healthy one's 4 after the history give 2, the others 4 each
    outer = labels["condition"] == "outer_race"
    assert len(target) == rec["sim2real"]["n_target"] == 2 + 4 * (len(set(
        labels["recording"].tolist())) - 1)
    assert _same_rows(target, x[outer])  # the recording detect does not score, adapted to
    assert not _same_rows(target, x[hist])  # the history never
    assert not _same_rows(Spy.asked[0], x[first]) and not _same_rows(Spy.asked[0], x[hist])
    assert rec["n_test"] == 2 + 4 * (len(set(labels["recording"][~outer].tolist())) - 1)
