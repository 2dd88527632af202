"""scripts/real_reference.py: the leave-one-width-out reference on real labels (README "What
labelled faults of the same rig give")."""


import numpy as np
import pandas as pd
import pytest

from scriptload import load_script


def _script():
    return load_script("real_reference")


def _labels():
    # healthy: one recording of 8 windows; ball at two widths, inner at two, 3 windows each
    rec, width, win = [97] * 8, [0.0] * 8, list(range(8))
    for i, (w, n) in enumerate([(0.1778, 3), (0.3556, 3), (0.1778, 3), (0.3556, 3)]):
        rec += [200 + i] * n
        width += [w] * n
        win += list(range(n))
    return {"defect_mm": np.array(width), "recording": np.array(rec),
            "window_index": np.array(win)}


def test_each_fold_holds_one_width_out_of_training_and_a_piece_of_the_healthy_record():
    mod = _script()
    labels = _labels()
    y = np.where(labels["defect_mm"] > 0, 1, 0)
    y[-1] = -1  # a row the task leaves out is in no fold
    fl = mod.folds(labels, y)
    assert [name for name, _, _ in fl] == ["0.007 in", "0.014 in"]
    tested = []
    for (name, tr, te), w in zip(fl, (0.1778, 0.3556)):
        assert not set(tr) & set(te)
        other = ({0.1778, 0.3556} - {w}).pop()
        assert set(np.round(labels["defect_mm"][tr], 4)) == {0.0, other}
        assert set(np.round(labels["defect_mm"][te], 4)) == {0.0, w}
        healthy = te[labels["defect_mm"][te] == 0]
        assert len(healthy) == 4 and np.all(np.diff(labels["window_index"][healthy]) == 1)
        tested += te.tolist()
    # every row with a class is tested exactly once; the left-out row never
    assert sorted(tested) == np.flatnonzero(y >= 0).tolist()


def test_training_classes_are_balanced_by_repetition():
    mod = _script()
    y = np.array([0, 0, 1, 1, 1, 1, 1, 2])
    rows = np.arange(8)
    out = mod.balanced_rows(rows, y)
    assert np.bincount(y[out]).tolist() == [5, 5, 5]
    assert set(out[y[out] == 2]) == {7} and set(out[y[out] == 0]) == {0, 1}


def test_a_single_width_or_too_short_a_healthy_record_is_refused():
    mod = _script()
    labels = _labels()
    labels["defect_mm"] = np.where(labels["defect_mm"] > 0, 0.1778, 0.0)
    with pytest.raises(mod.UserError, match=r"hold defect_mm \[0.1778\].*two values"):
        mod.folds(labels, np.where(labels["defect_mm"] > 0, 1, 0))
    labels = _labels()
    y = np.where(labels["defect_mm"] > 0, 1, 0)
    y[1:8] = -1  # one healthy window left for two folds
    with pytest.raises(mod.UserError, match="1 healthy windows"):
        mod.folds(labels, y)
    labels["load_hp"] = np.full(len(y), -1)  # loads unknown: nothing to hold out
    with pytest.raises(mod.UserError, match=r"load_hp \[-1.0\]"):
        mod.folds(labels, np.where(labels["defect_mm"] > 0, 1, 0), by="load")


def _import(tmp_path, spiky: bool):
    """A real-like import: a healthy noise recording and ball / inner recordings at two
    widths; the defective ones impulsive (spikes at a fixed period) where ``spiky``."""
    from brsbench.datasets.importer import import_recordings

    rng = np.random.default_rng(3)
    rows = []
    conds = [("healthy", 0.0, 0, 16)] + [(c, w, hp, 2) for c in ("ball", "inner_race")
                                          for w in (0.1778, 0.3556) for hp in (0, 1)]
    for i, (cond, w, hp, n) in enumerate(conds):
        x = rng.standard_normal(n * 2048)
        if cond != "healthy" and spiky:
            x[::97] += 25.0 if cond == "ball" else 8.0
        np.savez(tmp_path / f"r{i}.npz", acc=x)
        rows.append(dict(path=f"r{i}.npz", variable="acc", sample_rate_hz=12000.0, rpm=1800,
                         bearing="6205", condition=cond, defect_mm=w, load_hp=hp))
    pd.DataFrame(rows).to_csv(tmp_path / "t.csv", index=False)
    out = tmp_path / ("spiky" if spiky else "plain")
    import_recordings(source="files", src_dir=str(tmp_path), table=str(tmp_path / "t.csv"),
                      out_dir=str(out), channel="acc_y4", window=2048, progress=False)
    return str(out)


def test_a_signature_shared_across_widths_carries_and_noise_does_not(tmp_path, capsys):
    mod = _script()
    spiky = _import(tmp_path, spiky=True)
    r = mod.reference(spiky, "detect", "rms_kurtosis")
    assert r["balanced_accuracy"] == 1.0 and set(r["per_fold"]) == {"0.007 in", "0.014 in"}
    assert r["windows"] == 16 + 4 * 2 and r["confusion"].sum() == r["windows"]
    d = mod.reference(spiky, "diagnose", "rms_kurtosis")
    assert d["confusion"].shape == (4, 4) and d["windows"] == 32
    assert d["balanced_accuracy"] > 0.5  # healthy, ball and inner told apart by their spikes
    assert mod.reference(spiky, "detect", "majority")["balanced_accuracy"] == 0.5
    by_load = mod.reference(spiky, "detect", "rms_kurtosis", by="load")
    assert set(by_load["per_fold"]) == {"0 hp", "1 hp"} and by_load["windows"] == 24
    plain = _import(tmp_path, spiky=False)  # nothing tells the classes apart
    assert mod.reference(plain, "detect", "rms_kurtosis")["balanced_accuracy"] < 0.8
    out = tmp_path / "reference.md"
    assert mod.main(["--real", spiky, "--models", "majority,rms_kurtosis", "--out",
                     str(out)]) == 0
    text = out.read_text()
    assert "| rms_kurtosis | 1.00 | 1.00 | 1.00 | 1.00 |" in text and "## diagnose" in text
    assert "| healthy | 1.00 | 0.00 |" in text  # the confusion of the best, per true class
    assert mod.main(["--real", spiky, "--tasks", "size"]) == 2
    assert "--tasks holds ['size']" in capsys.readouterr().err
    assert mod.main(["--real", spiky, "--models", "nonesuch"]) == 2
    assert "not model configs of conf/model/" in capsys.readouterr().err
