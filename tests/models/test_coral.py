"""CORAL on the envelope lines (brsbench.models.coral, docs/model.md section 22): the alignment
against its closed form and an independent scipy reading of the same equations, its effect on
a shifted domain, the model's refusals, and the model in the bench: it gets the target's
windows and their lines' frequencies, never a label; its placebo is adapted alike; saved, it
reloads to the same probabilities."""

import os

import numpy as np
import pytest
import scipy.linalg
import sklearn
from sklearn.linear_model import LogisticRegression

from brsbench.errors import UserError
from brsbench.models import benchmark
from brsbench.models.classical import make_envelope_lines, needs_frequencies
from brsbench.models.coral import CoralLines, coral_align, make_coral_lines
from brsbench.models.persist import load_model
from brsbench.models.sim2real import PLACEBO_FACTOR
from brsbench.models.tasks import balanced_accuracy
from modelfiles import cli, edit_json
from tinyset import real_recordings

FS = 12000.0
FAMILIES = dict(harmonics=3, sidebands=[["bpfi", "fs"], ["fb", "fc"]], class_weight="balanced")


def _domains(seed=0, n=(4000, 3000), d=4):
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((d, d))
    b = rng.standard_normal((d, d))
    src = rng.standard_normal((n[0], d)) @ a + rng.normal(0, 3, d)
    tgt = rng.standard_normal((n[1], d)) @ b * 2.5 + rng.normal(0, 3, d)
    return src, tgt


def test_with_no_regularisation_the_source_takes_the_targets_mean_and_covariance():
    src, tgt = _domains()
    out = coral_align(src, tgt, reg=1e-12)
    np.testing.assert_allclose(out.mean(0), tgt.mean(0), atol=1e-9)
    np.testing.assert_allclose(np.cov(out, rowvar=False, bias=True),
                               np.cov(tgt, rowvar=False, bias=True),
                               rtol=1e-7, atol=1e-9)
    # and the rows keep their order: the map is affine, one row to one row
    lin = np.c_[src, np.ones(len(src))]
    coef = np.linalg.lstsq(lin, out, rcond=None)[0]
    np.testing.assert_allclose(lin @ coef, out, atol=1e-8)


def test_the_alignment_equals_scipys_reading_of_the_papers_equations():
    """Sun, Feng & Saenko's algorithm 1 on each domain's standardised features, written with
    scipy's matrix square roots and numpy's correlation matrices, at the default reg=1."""
    src, tgt = _domains(seed=3, n=(500, 200), d=6)
    zs = (src - src.mean(0)) / src.std(0)
    zt = (tgt - tgt.mean(0)) / tgt.std(0)
    cs = np.corrcoef(zs, rowvar=False) + np.eye(6)
    ct = np.corrcoef(zt, rowvar=False) + np.eye(6)
    want = (zs @ np.real(scipy.linalg.fractional_matrix_power(cs, -0.5))
            @ np.real(scipy.linalg.sqrtm(ct))) * tgt.std(0) + tgt.mean(0)
    np.testing.assert_allclose(coral_align(src, tgt, reg=1.0), want, rtol=1e-9, atol=1e-9)


def test_a_domain_aligned_to_itself_is_unmoved_and_a_constant_feature_stays_constant():
    src, _ = _domains(seed=1)
    np.testing.assert_allclose(coral_align(src, src), src, atol=1e-9)
    src[:, 2] = 4.0
    tgt = src * 3.0 + 1.0
    tgt[:, 2] = 7.0
    out = coral_align(src, tgt)
    assert np.all(np.isfinite(out)) and np.ptp(out[:, 2]) == 0 and out[0, 2] == 7.0
    # constant in the target alone (a line a machine never shows): the source reads the
    # target's constant there, whatever its own spread
    src2, tgt2 = _domains(seed=2)
    tgt2[:, 1] = -3.0
    out = coral_align(src2, tgt2)
    assert np.ptp(out[:, 1]) == 0 and out[0, 1] == -3.0 and np.isfinite(out).all()


def test_a_tiny_reg_on_collinear_features_stays_finite():
    """Two identical columns: the correlation matrix is singular, and at reg = 1e-300 its
    eigenvalues come out of round-off below zero; they are held at reg."""
    src, tgt = _domains(seed=4)
    src[:, 3], tgt[:, 3] = src[:, 0], tgt[:, 0]
    for reg in (1e-300, 1e-17, 1e-9):
        assert np.isfinite(coral_align(src, tgt, reg=reg)).all()


def test_coral_undoes_a_change_of_the_features_correlations():
    """The source's features uncorrelated; the target's (standardised) coupled by the
    symmetric square root of a correlation matrix, then stretched and moved column by column
    (a machine whose path couples the lines, with its own floors and gains), so that the
    classes lie along other directions. Standardising each domain alone does not undo it;
    CORAL's whitening and colouring does, to within what the target's own labels give."""
    rng = np.random.default_rng(11)
    y = rng.integers(0, 2, 8000)
    f = rng.standard_normal((8000, 3)) + np.c_[2.5 * y, 0 * y, 0 * y]

    def zscore(a):
        return (a - a.mean(0)) / a.std(0)

    couple = np.real(scipy.linalg.sqrtm(np.array([[1.0, 0.8, 0.0], [0.8, 1.0, 0.3],
                                                  [0.0, 0.3, 1.0]])))
    src, ys = f[:4000], y[:4000]
    tgt, yt = zscore(f[4000:]) @ couple * [2.0, 1.0, 0.5] + [3.0, -1.0, 2.0], y[4000:]

    alone = LogisticRegression().fit(zscore(src), ys).score(zscore(tgt), yt)
    aligned = LogisticRegression().fit(coral_align(src, tgt, reg=1e-6), ys).score(tgt, yt)
    oracle = LogisticRegression().fit(tgt, yt).score(tgt, yt)
    assert aligned > oracle - 0.01 and aligned > alone + 0.05


def test_coral_recovers_a_classifier_across_a_machines_floors_and_gains():
    """Two classes; the target's features are the source's, each stretched and moved (a new
    machine's line floors and gains). The source's classifier reads the target near chance;
    trained on the source aligned to the target's unlabelled rows, it reads it as well as
    one trained on the target's own labels."""
    rng = np.random.default_rng(5)
    y = rng.integers(0, 2, 6000)
    f = rng.standard_normal((6000, 3)) + np.c_[2.0 * y, -1.5 * y, 0 * y]
    src, ys = f[:3000], y[:3000]
    tgt, yt = f[3000:] * [3.0, 0.5, 2.0] + [5.0, -4.0, 1.0], y[3000:]
    plain = LogisticRegression().fit(src, ys).score(tgt, yt)
    aligned = LogisticRegression().fit(coral_align(src, tgt), ys).score(tgt, yt)
    oracle = LogisticRegression().fit(tgt, yt).score(tgt, yt)
    assert plain < 0.65 and aligned > oracle - 0.01 and oracle > 0.85


@pytest.mark.parametrize("reg", [0, -1.0, float("nan"), float("inf"), "a", True])
def test_a_bad_reg_is_refused_by_key(reg):
    with pytest.raises(UserError, match=r"model\.estimator\.reg"):
        make_coral_lines(sample_rate_hz=FS, reg=reg)
    est = make_coral_lines(sample_rate_hz=FS)
    est.reg = reg
    x = np.random.default_rng(0).standard_normal((4, 1, 2048))
    freqs = np.tile([30.0, 12.0, 140.0, 107.0, 162.0], (4, 1))
    with pytest.raises(UserError, match=r"model\.estimator\.reg"):
        with sklearn.config_context(enable_metadata_routing=True):
            est.fit(x, [0, 1, 0, 1], freqs=freqs, X_target=x, freqs_target=freqs)


def test_fitting_without_the_target_is_refused_naming_what_to_pass():
    est = make_coral_lines(sample_rate_hz=FS)
    x = np.random.default_rng(0).standard_normal((4, 1, 2048))
    freqs = np.tile([30.0, 12.0, 140.0, 107.0, 162.0], (4, 1))
    with pytest.raises(UserError, match="X_target"):
        est.fit(x, [0, 1, 0, 1], freqs=freqs)
    with pytest.raises(UserError, match="freqs_target"):
        est.fit(x, [0, 1, 0, 1], freqs=freqs, X_target=x)
    with pytest.raises(UserError, match="freqs_target"):
        est.fit(x, [0, 1, 0, 1], freqs=freqs, X_target=x, freqs_target=freqs[:2])
    with pytest.raises(UserError, match=r"X_target must be windows of the training windows' "
                                        r"shape \(1, 2048\)"):
        est.fit(x, [0, 1, 0, 1], freqs=freqs, X_target=x[:, :, :1024], freqs_target=freqs)
    nan_line = freqs.copy()
    nan_line[2, 0] = np.nan
    with pytest.raises(UserError, match=r"freqs_target must be finite frequencies > 0 Hz"):
        est.fit(x, [0, 1, 0, 1], freqs=freqs, X_target=x, freqs_target=nan_line)
    bad = x.copy()
    bad[1, 0, 5] = np.nan
    with pytest.raises(UserError, match=r"X_target must be windows of finite samples, got '1 of 4"):
        with sklearn.config_context(enable_metadata_routing=True):
            est.fit(x, [0, 1, 0, 1], freqs=freqs, X_target=bad, freqs_target=freqs)


@pytest.fixture(scope="module")
def synth(tmp_path_factory):
    from tinyset import rig

    return rig(tmp_path_factory.mktemp("coral") / "synth",
               defect_location=("ball", "inner", "outer"))


def test_adapted_to_its_own_training_windows_it_is_the_unadapted_model(synth):
    """Aligning a domain to itself moves nothing: CORAL fitted with its training windows as
    the target gives the probabilities of the family model fitted alone."""
    x, labels, _, _ = benchmark.load(synth)
    y = (np.asarray(labels["defect_mm"]) > 0).astype(int)
    plain = make_envelope_lines(sample_rate_hz=FS, **FAMILIES)
    coral = make_coral_lines(sample_rate_hz=FS, **FAMILIES)
    freqs = np.stack([labels[c] for c in needs_frequencies(coral)], 1)
    assert needs_frequencies(coral) == needs_frequencies(plain)
    with sklearn.config_context(enable_metadata_routing=True):
        plain.fit(x, y, freqs=freqs)
        coral.fit(x, y, freqs=freqs, X_target=x, freqs_target=freqs)
        np.testing.assert_allclose(coral.predict_proba(x, freqs=freqs),
                                   plain.predict_proba(x, freqs=freqs), atol=1e-6)
    assert coral.n_target_windows_ == len(x)


@pytest.fixture
def calls(monkeypatch):
    """Every keyword CoralLines.fit is given, in order (the model itself, then the placebo's
    copy), with its training windows."""
    seen = []
    fit = CoralLines.fit

    def spy(self, X, y=None, **kw):
        seen.append({"X": np.asarray(X), "y": np.asarray(y), **kw})
        return fit(self, X, y, **kw)

    monkeypatch.setattr(CoralLines, "fit", spy)
    return seen


@pytest.fixture
def readers(monkeypatch):
    """Every reading by a CoralLines: the reading model's count of target windows (which
    windows it was adapted to) and the windows it read."""
    seen = []
    predict = CoralLines.predict_proba

    def reader(self, X, **kw):
        seen.append((self.n_target_windows_, np.asarray(X)))
        return predict(self, X, **kw)

    monkeypatch.setattr(CoralLines, "predict_proba", reader)
    return seen


def _model():
    return make_coral_lines(sample_rate_hz=FS, **FAMILIES)


@pytest.fixture(scope="module")
def real_pair(tmp_path_factory):
    """The same 'real' windows imported twice, their labels swapped."""
    tmp = tmp_path_factory.mktemp("coral_real")
    levels = [("healthy", 1.0), ("ball", 1.0), ("inner_race", 1.0), ("outer_race", 1.0)]
    swapped = [("outer_race", 1.0), ("inner_race", 1.0), ("ball", 1.0), ("healthy", 1.0)]
    # each recording at its own speed, so that each window's line frequencies say which
    # recording (and which import) they are of
    rpms = [1700, 1750, 1800, 1850]
    return (real_recordings(tmp, levels, name="ra", rpms=rpms),
            real_recordings(tmp, swapped, name="rb", rpms=rpms))


def test_in_the_bench_it_adapts_to_the_real_windows_never_their_labels(synth, real_pair,
                                                                      tmp_path, calls):
    """split=sim2real: the model's fit gets the training windows with their frequencies and
    the real test windows with theirs (the test set's frequency columns), nothing else; the
    placebo is the model fitted again to the same real windows read at the placebo's
    frequencies; the same windows with their labels swapped give the same probabilities; a
    saved model reloads to them."""
    import pyarrow.parquet as pq

    probs = []
    for i, real in enumerate(real_pair):
        calls.clear()
        est = _model()
        rec = benchmark.run("coral", est, data_dir=synth, results_dir=str(tmp_path / f"r{i}"),
                            task="diagnose", split="sim2real", seed=0, save_model=True,
                            split_kwargs={"test_dir": real})
        # the model, its placebo's copy, then the copy adapted to the validation windows
        # and its placebo (test_validated_as_it_is_used_adapted_to_the_validation_windows)
        fit, placebo, _, _ = calls
        assert set(fit) == {"X", "y", "freqs", "X_target", "freqs_target"}  # no target label
        xr, lr, _, _ = benchmark.load(real)
        cols = needs_frequencies(est)
        np.testing.assert_array_equal(fit["X_target"], benchmark.inputs(real, "none"))
        np.testing.assert_array_equal(fit["freqs_target"],
                                      np.stack([lr[c] for c in cols], 1))
        assert len(fit["X"]) == rec["n_train"] and est.n_target_windows_ == rec["n_test"] == 32
        np.testing.assert_array_equal(placebo["X_target"], fit["X_target"])
        np.testing.assert_array_equal(placebo["freqs"], fit["freqs"])
        np.testing.assert_allclose(placebo["freqs_target"],
                                   fit["freqs_target"] * PLACEBO_FACTOR)
        # the record's placebo is the copy's reading at the moved lines, not the model's
        again = _model()
        with sklearn.config_context(enable_metadata_routing=True):
            again.fit(placebo["X"], placebo["y"], freqs=placebo["freqs"],
                      X_target=placebo["X_target"], freqs_target=placebo["freqs_target"])
            moved = np.stack([lr[c] for c in cols], 1) * PLACEBO_FACTOR
            said = again.classes_[again.predict_proba(xr, freqs=moved).argmax(1)]
            unadapted = est.classes_[est.predict_proba(xr, freqs=moved).argmax(1)]
        y_true = pq.read_table(os.path.join(os.path.dirname(rec["model_dir"]),
                                            rec["predictions"])).to_pandas()["y_true"].to_numpy()
        got = rec["sim2real"]["controls"]["placebo"]["balanced_accuracy"]
        assert got == pytest.approx(balanced_accuracy(y_true, said), abs=1e-12)
        assert not np.array_equal(said, unadapted)  # the copy is not the model read moved
        assert rec["sim2real"]["target_part"] == "test"
        pred = pq.read_table(os.path.join(os.path.dirname(rec["model_dir"]),
                                          rec["predictions"])).to_pandas()
        probs.append(pred.filter(like="p_").to_numpy())
        loaded, desc = load_model(rec["model_dir"])
        assert type(loaded) is CoralLines and loaded.n_target_windows_ == 32
        kw = {"freqs": np.stack([lr[c] for c in desc["frequency_columns"]], 1)}
        with sklearn.config_context(enable_metadata_routing=True):
            np.testing.assert_allclose(loaded.predict_proba(xr, **kw),
                                       est.predict_proba(xr, **kw), rtol=1e-9)
    np.testing.assert_array_equal(probs[0], probs[1])


def test_validated_as_it_is_used_adapted_to_the_validation_windows(synth, real_pair,
                                                                   tmp_path, calls, readers):
    """``split.validate_adapted`` (true by default): the validation score is a copy's,
    trained on the same windows and adapted to the validation windows and their frequencies
    (never their labels), as the run's model was to the real ones; its placebo's copy is
    adapted to them at the placebo's frequencies; the val offsets are chosen on the copy's
    probabilities. The saved model is the one adapted to the real windows. With the option
    false, the model adapted to the real windows reads the validation windows, as before."""
    from brsbench.models.sim2real import apply_offsets
    from brsbench.models.tasks import full_proba

    real = real_pair[0]
    rec = benchmark.run("coral", _model(), data_dir=synth, results_dir=str(tmp_path / "a"),
                        task="diagnose", split="sim2real", seed=0, save_model=True,
                        split_kwargs={"test_dir": real})
    fit, _, vfit, vplacebo = calls
    est = _model()
    data = benchmark.prepare(benchmark.RunSpec(
        model_name="coral", data_dir=synth, results_dir="unused", task="diagnose",
        split="sim2real", seed=0, split_kwargs={"test_dir": real}))
    cols = needs_frequencies(est)
    xv = data.x[data.val]
    fv = np.stack([data.rows(data.val)[c] for c in cols], 1)
    assert set(vfit) == {"X", "y", "freqs", "X_target", "freqs_target"}  # no validation label
    np.testing.assert_array_equal(vfit["X"], fit["X"])
    np.testing.assert_array_equal(vfit["y"], fit["y"])
    np.testing.assert_array_equal(vfit["X_target"], xv)
    np.testing.assert_array_equal(vfit["freqs_target"], fv)
    np.testing.assert_array_equal(vplacebo["X_target"], xv)
    np.testing.assert_allclose(vplacebo["freqs_target"], fv * PLACEBO_FACTOR)
    v = rec["sim2real"]["validation"]
    assert v["adapted"] is True and v["adapted_seconds"] > 0 and v["windows"] == len(xv)
    assert v["adapted_part"] == "test" and v["adapted_windows"] == len(xv)
    # the validation windows were read by the copies adapted to them (the model's and its
    # placebo's), never by the model adapted to the real windows
    flat = xv.reshape(len(xv), -1)
    on_val = [n for n, x in readers if len(x) == len(xv)
              and np.array_equal(x.reshape(len(x), -1), flat)]
    assert on_val == [len(xv), len(xv)]
    with sklearn.config_context(enable_metadata_routing=True):
        est.fit(vfit["X"], vfit["y"], freqs=vfit["freqs"], X_target=xv, freqs_target=fv)
        pv = full_proba(est.predict_proba(xv, freqs=fv), est.classes_, len(data.class_names))
    yv = data.y[data.val]
    assert v["balanced_accuracy"] == pytest.approx(balanced_accuracy(yv, pv.argmax(1)),
                                                   abs=1e-12)
    offsets = rec["sim2real"]["corrected"]["val_offsets"]
    assert offsets["validation_balanced_accuracy"] == pytest.approx(balanced_accuracy(
        yv, apply_offsets(pv, np.asarray(offsets["offsets"])).argmax(1)), abs=1e-12)
    loaded, _ = load_model(rec["model_dir"])
    assert loaded.n_target_windows_ == rec["sim2real"]["n_target"] != len(xv)

    calls.clear()
    off = benchmark.run("coral", _model(), data_dir=synth, results_dir=str(tmp_path / "b"),
                        task="diagnose", split="sim2real", seed=0,
                        split_kwargs={"test_dir": real, "validate_adapted": False})
    assert len(calls) == 2 and off["sim2real"]["validation"]["adapted"] is False
    assert "adapted_seconds" not in off["sim2real"]["validation"]
    with sklearn.config_context(enable_metadata_routing=True):
        own = full_proba(loaded.predict_proba(xv, freqs=fv), loaded.classes_,
                         len(data.class_names))
    assert off["sim2real"]["validation"]["balanced_accuracy"] == pytest.approx(
        balanced_accuracy(yv, own.argmax(1)), abs=1e-12)
    assert off["sim2real"]["model"] == rec["sim2real"]["model"]  # the real score unmoved


def test_the_board_marks_an_adapted_validation_and_never_mixes_the_two(synth, real_pair,
                                                                      tmp_path):
    """The board marks a validation adapted alike ``(a)`` and says what it is; an adapting
    model read the other way says so; seeds validated both ways are refused as one entry."""
    from brsbench.models.leaderboard import MixedDatasetsError, build

    def board(name, **kw):
        for seed, adapted in kw.items():
            benchmark.run("coral", _model(), data_dir=synth, results_dir=str(tmp_path / name),
                          task="diagnose", split="sim2real", seed=int(seed[1:]),
                          split_kwargs={"test_dir": real_pair[0],
                                        "validate_adapted": adapted})
        return build(str(tmp_path / name), plots=False)

    md, rows, _ = board("a", s0=True)
    assert rows[0]["validation_adapted"] is True
    assert "| 1 | coral (pick) |" in md and "(a) |" in md
    assert "(a): a model that adapts, validated as it is used" in md
    assert "without (a)" not in md
    md, rows, _ = board("b", s0=False)
    assert rows[0]["validation_adapted"] is False and "(a) |" not in md
    assert "An adapting model without (a) read the validation windows through" in md
    with pytest.raises(MixedDatasetsError, match=r"diagnose/sim2real/coral: the seeds were "
                                                 r"validated 2 ways .*rerun the older seeds"):
        board("c", s0=True, s1=False)
    # a model that adapts to nothing says neither, beside another import too
    benchmark.run("plain", make_envelope_lines(sample_rate_hz=FS, **FAMILIES), data_dir=synth,
                  results_dir=str(tmp_path / "d"), task="diagnose", split="sim2real", seed=0,
                  split_kwargs={"test_dir": real_pair[0], "target_part": "dir",
                                "target_dir": real_pair[1]})
    md, rows, _ = build(str(tmp_path / "d"), plots=False)
    assert rows[0]["validation_adapted"] is None
    assert "(a)" not in md and "without (a)" not in md


@pytest.mark.parametrize("part", ["first_half", "dir"])
def test_the_validating_copy_mirrors_the_target_part(synth, real_pair, tmp_path, calls, part,
                                                     readers):
    """``first_half``: the copy adapts to the first half in time of each validation
    simulation and scores the second halves; ``dir``: to every other validation simulation
    of each class, scoring the others: never a window it adapted to, as the run's scored
    windows are not. ``validate_adapted=null`` is the default, true."""
    kw = {"target_dir": real_pair[1]} if part == "dir" else {}
    split_kwargs = {"test_dir": real_pair[0], "target_part": part, "validate_adapted": None,
                    **kw}
    rec = benchmark.run("coral", _model(), data_dir=synth, results_dir=str(tmp_path),
                        task="diagnose", split="sim2real", seed=0, split_kwargs=split_kwargs)
    vfit = calls[2]
    data = benchmark.prepare(benchmark.RunSpec(
        model_name="coral", data_dir=synth, results_dir="unused", task="diagnose",
        split="sim2real", seed=0, split_kwargs=split_kwargs))
    labels, y = data.rows(data.val), data.y[data.val]
    if part == "first_half":
        seen = benchmark.first_half(labels)
    else:
        sims = {c: np.unique(labels["sim_id"][y == c]) for c in np.unique(y)}
        seen = np.array([s in sims[c][1::2] for s, c in zip(labels["sim_id"], y)])
    assert 2 <= seen.sum() < len(y)
    np.testing.assert_array_equal(vfit["X_target"], data.x[data.val][seen])
    v = rec["sim2real"]["validation"]
    assert v["adapted"] is True and v["adapted_part"] == part
    assert v["adapted_windows"] == seen.sum() and v["windows"] == (~seen).sum()
    # the copies (the model's and its placebo's: adapted to the seen windows) read exactly
    # the windows they did not adapt to, of every class
    scored = data.x[data.val][~seen]
    on_val = [n for n, x in readers if x.shape == scored.shape and np.array_equal(x, scored)]
    assert on_val == [seen.sum(), seen.sum()]
    assert set(y[~seen]) == set(y)
    if part == "dir":  # no simulation both adapted to and scored
        assert not set(labels["sim_id"][seen]) & set(labels["sim_id"][~seen])


def test_the_validation_parts_are_refused_where_the_copy_has_too_little():
    """One window per validation simulation leaves no first half to adapt to: refused by the
    key with the fix, before any fit (``execute`` asks first)."""
    spec = benchmark.RunSpec(model_name="coral", data_dir="unused", results_dir="unused",
                             task="diagnose", split="sim2real", seed=0,
                             split_kwargs={"test_dir": "unused", "target_part": "first_half"})
    labels = {"sim_id": np.array([1, 2, 3, 4]), "window_index": np.zeros(4, dtype=int)}
    with pytest.raises(UserError, match=r"split.validate_adapted must be false for this "
                                        r"validation set.*adapts the copy that validates model "
                                        r"'coral' to 0 of the 4 validation windows.*"
                                        r"split.validate_adapted=false"):
        benchmark.Sim2RealStep.validation_parts(spec, labels, np.array([0, 0, 1, 1]))
    spec.split_kwargs["target_part"] = "dir"
    seen, scored = benchmark.Sim2RealStep.validation_parts(spec, labels, np.array([0, 0, 1, 1]))
    assert seen.tolist() == [False, True, False, True] and (scored == ~seen).all()
    # a class of one validation simulation is scored, never only adapted to; one class of
    # one simulation each leaves nothing to adapt to
    y = np.array([0, 1, 1, 1, 1, 1, 2])
    labels = {"sim_id": np.arange(1, 8), "window_index": np.zeros(7, dtype=int)}
    seen, scored = benchmark.Sim2RealStep.validation_parts(spec, labels, y)
    assert seen.tolist() == [False, False, True, False, True, False, False]
    labels = {"sim_id": np.arange(1, 6), "window_index": np.zeros(5, dtype=int)}
    with pytest.raises(UserError, match=r"to 1 of the 5 validation windows and scores 4 \(of "
                                        r"4 of the 4 classes\)"):
        benchmark.Sim2RealStep.validation_parts(spec, labels, np.array([0, 1, 1, 2, 3]))


@pytest.mark.parametrize("value", ["yes", 1, [True]])
def test_a_bad_validate_adapted_is_refused_by_key(synth, real_pair, tmp_path, value):
    with pytest.raises(UserError, match=r"split.validate_adapted must be true or false"):
        benchmark.run("coral", _model(), data_dir=synth, results_dir=str(tmp_path),
                      task="diagnose", split="sim2real", seed=0,
                      split_kwargs={"test_dir": real_pair[0], "validate_adapted": value})


def test_first_half_and_another_import_hand_over_their_own_frequencies(synth, real_pair,
                                                                       tmp_path, calls):
    """``split.target_part=first_half``: the first half of each recording and its rows'
    frequencies; ``dir``: every window of the other import and its frequency columns."""
    _, lr, _, _ = benchmark.load(real_pair[0])
    cols = needs_frequencies(_model())
    other = real_recordings(tmp_path, [("healthy", 1.0), ("ball", 2.0)], name="rc",
                            rpms=[1600, 1950])
    for part, kw in (("first_half", {}), ("dir", {"target_dir": other})):
        calls.clear()
        rec = benchmark.run("coral", _model(), data_dir=synth, results_dir=str(tmp_path / part),
                            task="diagnose", split="sim2real", seed=0,
                            split_kwargs={"test_dir": real_pair[0], "target_part": part, **kw})
        fit = calls[0]
        assert len(np.unique(fit["freqs_target"][:, 0])) > 1  # the recordings' own speeds
        n = rec["sim2real"]["n_target"]
        assert len(fit["X_target"]) == len(fit["freqs_target"]) == n
        src = lr if part == "first_half" else benchmark.load(other)[1]
        want = np.stack([src[c] for c in cols], 1)
        if part == "first_half":
            want = want[benchmark.first_half(lr)]
        np.testing.assert_array_equal(fit["freqs_target"], want)


def test_a_split_of_one_dataset_refuses_it(synth, tmp_path):
    with pytest.raises(UserError, match="split must be sim2real for model 'coral'"):
        benchmark.run("coral", make_coral_lines(sample_rate_hz=FS, **FAMILIES), data_dir=synth,
                      results_dir=str(tmp_path / "s"), task="detect", split="iid", seed=0)
    assert not os.path.exists(tmp_path / "s")


def test_a_saved_aligned_model_names_its_target_and_predict_holds_it_to_it(synth, real_pair,
                                                                           tmp_path, capsys):
    """model.json's ``adapted_to`` names the import whose windows the model was aligned to;
    brsbench-predict applies it to that import's windows, refuses another import's by
    data_dir (naming the import it was adapted to and the fixes), and with other_target=true
    applies it as adapted, saying so in the summary; a model.json without the field, or one
    given to a model that adapts to nothing, is refused by its key."""
    import json

    from brsbench.models.data import content_hash
    from brsbench.models.persist import predict_dataset

    real, other = real_pair
    rec = benchmark.run("coral", _model(), data_dir=synth, results_dir=str(tmp_path / "r"),
                        task="diagnose", split="sim2real", seed=0, save_model=True,
                        split_kwargs={"test_dir": real})
    _, desc = load_model(rec["model_dir"])
    manifest = benchmark.load(real)[3]
    assert desc["adapted_to"] == {"name": manifest["name"],
                                  "dataset_hash": manifest["dataset_hash"],
                                  "content_hash": content_hash(manifest), "path": real,
                                  "test_content_hash": content_hash(manifest),
                                  "test_path": real, "part": "test", "windows": 32,
                                  "adaptation": "coral_lines"}
    cols, summary = predict_dataset(rec["model_dir"], real)
    assert summary["adapted_to"]["same_import"] is True
    assert not summary["adapted_to"]["readapted_by_adabn"]
    assert "adapted_window" not in cols  # part=test: the run scored the windows it saw
    with pytest.raises(UserError, match="adabn must be false for a model adapted by "
                                        "coral_lines"):
        predict_dataset(rec["model_dir"], real, adabn=True)
    # the same windows, labels swapped, are another import: its content differs
    assert content_hash(benchmark.load(other)[3]) != desc["adapted_to"]["content_hash"]
    code, err = cli(capsys, f"model={rec['model_dir']}", f"data_dir={other}",
                    f"out_dir={tmp_path / 'p'}")
    assert code != 0 and not os.path.exists(tmp_path / "p")
    assert f"data_dir must be the import the model was adapted to, '{manifest['name']}'" in err
    assert desc["adapted_to"]["content_hash"] in err
    assert f"split.target_dir={other}" in err and "other_target=true" in err
    assert "adabn=true" not in err  # CORAL is not redone by batch-norm statistics
    cols2, summary2 = predict_dataset(rec["model_dir"], other, other_target=True)
    assert summary2["adapted_to"]["same_import"] is False
    np.testing.assert_array_equal(cols2["p_ball"], cols["p_ball"])  # the same windows
    code, _, printed = cli(capsys, f"model={rec['model_dir']}", f"data_dir={other}",
                           f"out_dir={tmp_path / 'q'}", "other_target=true", out=True)
    assert code == 0 and "another import, applied as adapted there" in printed
    said = json.loads((tmp_path / "q" / "summary.json").read_text())
    assert said["adapted_to"]["name"] == manifest["name"]

    # saved before models named their target: refused with the fixes, applied when asked
    edit_json(rec["model_dir"], lambda d: d.pop("adapted_to"))
    code, err = cli(capsys, f"model={rec['model_dir']}", f"data_dir={real}",
                    f"out_dir={tmp_path / 'z'}")
    assert code != 0 and "names no import it was adapted to" in err
    assert "re-save" in err and "other_target=true" in err and "damaged" not in err
    _, old = predict_dataset(rec["model_dir"], real, other_target=True)
    assert old["adapted_to"]["named"] is False
    assert old["adapted_to"]["adaptation"] == "coral_lines"  # named as a saving run names it
    edit_json(rec["model_dir"], lambda d: d.update(adapted_to="ra"))
    code, err = cli(capsys, f"model={rec['model_dir']}", f"data_dir={real}",
                    f"out_dir={tmp_path / 'z'}")
    assert code != 0 and "adapted_to must be a mapping naming the import" in err
    edit_json(rec["model_dir"], lambda d: d.update(adapted_to={**desc["adapted_to"],
                                                               "windows": 1}))
    code, err = cli(capsys, f"model={rec['model_dir']}", f"data_dir={real}",
                    f"out_dir={tmp_path / 'z'}")
    assert code != 0 and "adapted_to.windows" in err


def test_a_model_that_adapts_to_nothing_names_no_target(synth, real_pair, tmp_path):
    from brsbench.models.persist import predict_dataset

    rec = benchmark.run("lines", make_envelope_lines(sample_rate_hz=FS, **FAMILIES),
                        data_dir=synth, results_dir=str(tmp_path / "r"), task="diagnose",
                        split="sim2real", seed=0, save_model=True,
                        split_kwargs={"test_dir": real_pair[0]})
    _, desc = load_model(rec["model_dir"])
    assert "adapted_to" not in desc
    _, summary = predict_dataset(rec["model_dir"], real_pair[1])
    assert "adapted_to" not in summary
    with pytest.raises(UserError, match="other_target must be false for a model that adapts "
                                        "to nothing"):
        predict_dataset(rec["model_dir"], real_pair[1], other_target=True)


def test_a_model_adapted_to_another_import_or_a_first_half_is_held_to_its_run(synth, real_pair,
                                                                             tmp_path):
    """``split.target_part=dir``: the model adapted to the other import applies to it and to
    the import its run scored, and no third; ``first_half``: applied to its import, the
    windows it was adapted to (the first half of each recording) are marked and left out of
    the votes and the score, which then reads the windows its run scored."""
    from brsbench.models.data import content_hash
    from brsbench.models.persist import predict_dataset

    real, other = real_pair
    third = real_recordings(tmp_path, [("healthy", 1.5), ("ball", 1.5)], name="rd",
                            rpms=[1650, 1900])
    rec = benchmark.run("coral", _model(), data_dir=synth, results_dir=str(tmp_path / "d"),
                        task="diagnose", split="sim2real", seed=0, save_model=True,
                        split_kwargs={"test_dir": real, "target_part": "dir",
                                      "target_dir": other})
    _, desc = load_model(rec["model_dir"])
    t = desc["adapted_to"]
    assert (t["path"], t["test_path"], t["part"]) == (other, real, "dir")
    assert t["content_hash"] == content_hash(benchmark.load(other)[3]) != t["test_content_hash"]
    _, on_target = predict_dataset(rec["model_dir"], other)
    _, on_test = predict_dataset(rec["model_dir"], real)
    assert on_target["adapted_to"]["same_import"] and not on_target["adapted_to"][
        "run_test_import"]
    assert on_test["adapted_to"]["run_test_import"] and not on_test["adapted_to"][
        "same_import"]
    assert on_test["balanced_accuracy"] == pytest.approx(
        rec["sim2real"]["model"]["balanced_accuracy"], abs=1e-12)
    with pytest.raises(UserError, match=r"or the one its run scored \("):
        predict_dataset(rec["model_dir"], third)

    rec = benchmark.run("coral", _model(), data_dir=synth, results_dir=str(tmp_path / "h"),
                        task="diagnose", split="sim2real", seed=0, save_model=True,
                        split_kwargs={"test_dir": real, "target_part": "first_half"})
    _, desc = load_model(rec["model_dir"])
    _, lr, _, _ = benchmark.load(real)
    want = np.flatnonzero(benchmark.first_half(lr)).tolist()
    assert desc["adapted_to"]["rows"] == want and desc["adapted_to"]["windows"] == len(want)
    cols, summary = predict_dataset(rec["model_dir"], real)
    np.testing.assert_array_equal(np.flatnonzero(cols["adapted_window"]), want)
    assert summary["adapted_windows_left_out"] == len(want) == 16
    assert summary["windows_scored"] == rec["n_test"] == 16
    assert summary["balanced_accuracy"] == pytest.approx(
        rec["sim2real"]["model"]["balanced_accuracy"], abs=1e-12)
    # with a named history, the history's AUROC reads every other window, those the model
    # was adapted to among them (unlabelled, as the board's figure reads the import less the
    # history), though the votes leave those out
    from brsbench.models.sim2real import history_auroc

    healthy = int(np.unique(np.asarray(lr["recording"])[np.asarray(lr["condition"])
                                                       == "healthy"])[0])
    cols, summary = predict_dataset(rec["model_dir"], real, history_recordings=[healthy])
    names = desc["class_names"]
    full = np.stack([np.asarray(cols[f"p_{n}"]) for n in names], 1)
    mask, seen = np.asarray(cols["history"]), np.asarray(cols["adapted_window"])
    rest = ~mask & ~seen
    assert mask.any() and (~mask != rest).any()  # the votes leave the adapted windows out
    got = summary["history"]["auroc_against_target"]
    assert got == pytest.approx(history_auroc(full[mask], full[~mask], names.index("healthy")),
                                abs=1e-12)
    assert got != pytest.approx(history_auroc(full[mask], full[rest], names.index("healthy")),
                                abs=1e-12)
    # the history's first half is the adapter's too: counted once, among the adapted windows
    assert summary["history_windows_left_out"] == int((mask & ~seen).sum())
    assert summary["adapted_windows_left_out"] == int(seen.sum())
    assert summary["windows_scored"] == int((rest & (np.asarray(cols["condition"]) !=
                                                     "unknown")).sum())
