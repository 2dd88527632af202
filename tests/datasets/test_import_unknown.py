"""A recording of unknown condition: imported beside labelled ones (``condition=unknown``, an
empty ``defect_mm``), kept out of every task's training and scoring, and given its classes by
``brsbench-predict`` like any other."""

import json
import math
import re

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from brsbench.datasets.importer import import_recordings
from brsbench.datasets import load_windows
from brsbench.datasets.read import read_manifest
from brsbench.models import benchmark
from brsbench.models.classical import make_logreg
from brsbench.models.persist import predict_dataset
from brsbench.models.tasks import class_of, targets, task_rows
from tinyset import rig

FS = 12000.0


def _recordings(tmp_path, rows):
    """Noise files at 12 kHz, one per row (``(recording, condition, defect_mm)``), and the
    table listing them."""
    rng = np.random.default_rng(3)
    table = []
    for rec, cond, width in rows:
        level = 1.0 if cond == "healthy" else 3.0  # a louder recording for a fault
        np.savez(tmp_path / f"r{rec}.npz", acc=level * rng.standard_normal(int(FS * 1.0)))
        table.append(dict(recording=rec, path=f"r{rec}.npz", variable="acc",
                          sample_rate_hz=FS, rpm=1800, bearing="6205", condition=cond,
                          defect_mm=width))
    pd.DataFrame(table).to_csv(tmp_path / "table.csv", index=False)
    return dict(source="files", table=str(tmp_path / "table.csv"), channel="acc_y4",
                sample_rate_hz=FS, window=2048, progress=False)


MIXED = [(1, "healthy", 0.0), (2, "ball", 0.3), (3, "unknown", None), (4, "unknown", None)]


def test_unknown_recordings_import_with_null_labels(tmp_path):
    out = tmp_path / "mine"
    rep = import_recordings(**_recordings(tmp_path, MIXED), out_dir=str(out))
    assert rep.recordings == 4
    _, lab = load_windows(str(out))
    t = lab.to_pandas()
    unk = t[t.condition == "unknown"]
    assert len(unk) == 10 and set(unk.recording) == {3, 4}
    assert unk.defect.isna().all() and unk.defect_mm.isna().all()
    assert (unk.size_class == -1).all()
    known = t[t.condition != "unknown"]
    assert known.defect.notna().all() and list(known.defect.unique()) == [False, True]
    _, man = read_manifest(str(out))
    assert [s["defect_mm"] for s in man["sources"]] == [0.0, 0.3, None, None]
    assert "NaN" not in (out / "manifest.json").read_text()  # strict JSON
    meta = benchmark.load(str(out))[2]
    assert meta["class_sizes_mm"] == [0.0, 0.3]  # the classes are the labelled ones'
    assert meta["nullable_labels"] == ["defect"]  # the one label that may be null
    card = (out / "README.md").read_text()
    # each recording beside the file it was read from
    assert re.search(r"^\| 3 \| `r3.npz` \| unknown \| - \|", card, re.M)
    assert "condition `unknown`" in card
    # the tasks pose none of its rows: no class, no training row, no test row
    labels = {k: np.asarray(v) for k, v in lab.to_pydict().items()}
    meta = {"class_names": ["healthy", "0.3mm"], "class_sizes_mm": [0.0, 0.3]}
    is_unknown = labels["condition"] == "unknown"
    for task in ("detect", "size"):
        y, _, _ = targets(task, labels, meta)
        assert (y[is_unknown] == -1).all() and (y[~is_unknown] >= 0).all()
        assert not task_rows(task, labels)[is_unknown].any()
    assert (class_of("diagnose", labels, None)[is_unknown] == -1).all()
    assert not task_rows("diagnose", labels)[is_unknown].any()
    assert task_rows("diagnose", labels)[~is_unknown].all()
    # two variables of one unknown file are not two labels of one recording (NaN == NaN)
    np.savez(tmp_path / "two.npz", a=np.ones(5000), b=np.ones(5000))
    pd.DataFrame([dict(recording=k, path="two.npz", variable=v, sample_rate_hz=FS, rpm=1800,
                       bearing="6205", condition="unknown", defect_mm=None)
                  for k, v in ((1, "a"), (2, "b"))]).to_csv(tmp_path / "two.csv", index=False)
    import_recordings(source="files", table=str(tmp_path / "two.csv"), sample_rate_hz=FS,
                      out_dir=str(tmp_path / "two"), progress=False)


@pytest.mark.parametrize("width, match", [
    (0.3, r"condition unknown with defect_mm 0.3; leave defect_mm empty"),
    (0.0, r"condition unknown with defect_mm 0.0; leave defect_mm empty"),
])
def test_an_unknown_recording_with_a_width_is_refused(width, match, tmp_path):
    with pytest.raises(ValueError, match=match):
        import_recordings(**_recordings(tmp_path, [(1, "unknown", width)]),
                          out_dir=str(tmp_path / "out"))
    assert not (tmp_path / "out").exists()


def test_a_labelled_recording_still_needs_its_width(tmp_path):
    with pytest.raises(ValueError, match=r"defect_mm is empty"):
        import_recordings(**_recordings(tmp_path, [(1, "ball", None)]),
                          out_dir=str(tmp_path / "out"))
    with pytest.raises(ValueError, match=r"condition 'spall' is not one of .*'unknown'"):
        import_recordings(**_recordings(tmp_path, [(1, "spall", 0.3)]),
                          out_dir=str(tmp_path / "out"))


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """A detector saved with save_model=true, the synthetic set it was trained on, and an
    import of MIXED (two labelled recordings, two unknown) to apply it to."""
    tmp = tmp_path_factory.mktemp("saved")
    synth = rig(tmp / "synth", duration_s=0.5, replicates=2)
    results = tmp / "results"
    benchmark.run("logreg", make_logreg(sample_rate_hz=FS), data_dir=synth,
                  results_dir=str(results), task="detect", split="iid", seed=0,
                  save_model=True)
    mine = tmp / "mine"
    import_recordings(**_recordings(tmp, MIXED), out_dir=str(mine))
    return benchmark.result_path(str(results), "detect", "iid", "logreg", 0), synth, mine


def test_predict_gives_unknown_recordings_their_classes_and_scores_only_the_known(saved,
                                                                                  tmp_path,
                                                                                  capsys):
    model, synth, mine = saved
    results = tmp_path / "results"
    cols, summary = predict_dataset(model, str(mine))
    by = {r["recording"]: r for r in summary["recordings"]}
    assert by[3]["true"] is None and by[4]["true"] is None
    assert by[1]["true"] == "healthy" and by[2]["true"] == "defective"
    assert by[3]["vote"] in ("healthy", "defective") and by[3]["windows"] == 5
    assert summary["windows"] == 20 and summary["windows_scored"] == 10  # the known ones
    # beside each vote, the family its envelope carries: noise carries none, read as
    # scripts/signatures.py reads it (the same heights, every window of the recording)
    from brsbench.analysis.signatures import family_heights
    from brsbench.models.data import load

    x, labels, _, _ = load(str(mine))
    for rec, r in by.items():
        assert r["envelope"] == "none"
        rows = np.asarray(labels["recording"]) == rec
        i = np.flatnonzero(rows)[0]
        assert r["envelope_db"] == pytest.approx(family_heights(
            x[rows, 0, :], FS, {"bpfo": labels["bpfo_hz"][i], "bpfi": labels["bpfi_hz"][i],
                                "bsf": labels["fb_hz"][i] / 2}))
    # the per-window table keeps the null defect of an unknown window
    unk = np.asarray(cols["condition"]) == "unknown"
    assert all(v is None for v in np.asarray(cols["defect"])[unk])
    assert all(math.isnan(v) for v in np.asarray(cols["defect_mm"])[unk])
    # the CLI writes that table as Parquet, nulls and all
    from brsbench.cli.predict import main as predict_main

    predict_main([f"model={model}", f"data_dir={mine}", f"out_dir={tmp_path / 'pred'}"])
    t = pq.read_table(tmp_path / "pred" / "predictions.parquet").to_pandas()
    assert t.defect[t.condition == "unknown"].isna().all() and len(t) == 20
    s = json.loads((tmp_path / "pred" / "summary.json").read_text())
    assert s["windows_scored"] == 10
    assert [r["envelope"] for r in s["recordings"]] == ["none"] * 4
    assert "| vote | envelope carries |" in capsys.readouterr().out
    # a sim-to-real test on recordings of which none is labelled is refused, naming why
    only = tmp_path / "only"
    (tmp_path / "other").mkdir()
    import_recordings(**_recordings(tmp_path / "other", [(7, "unknown", None)]),
                      out_dir=str(only))
    with pytest.raises(ValueError, match=r"split.test_dir.*\['unknown'\].*brsbench-predict"):
        benchmark.run("logreg", make_logreg(sample_rate_hz=FS), data_dir=synth,
                      results_dir=str(results), task="detect", split="sim2real", seed=0,
                      split_kwargs={"test_dir": str(only)})


def test_the_torch_loader_hands_a_null_defect_out_as_none(tmp_path):
    from brsbench.datasets.torch import ShardedWindows

    out = tmp_path / "mine"
    import_recordings(**_recordings(tmp_path, MIXED), out_dir=str(out))
    items = list(ShardedWindows(str(out), labels=("defect", "condition")))
    assert len(items) == 20
    by = {}
    for _, lab in items:
        by.setdefault(lab["condition"], set()).add(lab["defect"] if lab["defect"] is None
                                                   else bool(lab["defect"]))
    assert by == {"healthy": {False}, "ball": {True}, "unknown": {None}}


def test_a_null_defect_on_a_labelled_row_is_refused():
    labels = {"sim_id": np.array([0, 1]), "condition": np.array(["ball", "unknown"]),
              "defect": np.array([None, None], dtype=object),
              "defect_mm": np.array([0.3, np.nan])}
    with pytest.raises(ValueError, match=r"defect is null on 1 row\(s\) of condition \['ball'\]"):
        class_of("detect", labels, None)
    labels["condition"] = np.array(["unknown", "unknown"])
    assert list(class_of("detect", labels, None)) == [-1, -1]


def test_statistics_pool_an_import_s_windows_by_condition(tmp_path):
    """A label an import does not know is NaN (clearance and SNR always, an unknown
    recording's width): its windows pool into one group per condition, not one per window."""
    from brsbench.datasets.stats import summarize

    out = tmp_path / "mine"
    import_recordings(**_recordings(tmp_path, MIXED), out_dir=str(out))
    groups = summarize(str(out))["groups"]
    assert [(g["key"], g["windows"]) for g in groups] == [
        ("speed_rpm=1800 defect_mm=0 clearance_um=nan snr_db=nan", 5),
        ("speed_rpm=1800 defect_mm=0.3 clearance_um=nan snr_db=nan", 5),
        ("speed_rpm=1800 defect_mm=nan clearance_um=nan snr_db=nan", 10)]


def test_predict_sets_the_alarm_on_a_named_healthy_history(saved, tmp_path, capsys):
    """brsbench-predict with history_recordings: the first half of each named recording sets
    the healthy decision (99 % of its windows called healthy, the offset the board's history
    threshold computes from the same probabilities), every window gets its class under it
    beside the one as the model stands, the history's windows are marked and left out of the
    votes and the score under it; refused by key: an unknown recording, a fraction without
    recordings."""
    from brsbench.models.sim2real import history_offsets

    model, synth, mine = saved
    plain, stands = predict_dataset(model, str(mine))
    cols, summary = predict_dataset(model, str(mine), history_recordings=[1])
    h = summary["history"]
    mask = np.asarray(cols["history"])
    rec, win = np.asarray(cols["recording"]), np.asarray(cols["window_index"])
    assert mask.sum() == h["history_windows"] == 2  # recording 1's first 2 of 5 windows
    assert set(win[mask]) == {0, 1} and (rec[mask] == 1).all()
    full = np.stack([plain["p_healthy"], plain["p_defective"]], 1)
    np.testing.assert_allclose(h["offsets"], history_offsets(full[mask], 0, 99.0))
    np.testing.assert_array_equal(cols["predicted"], plain["predicted"])  # as it stands
    assert h["history_called_healthy"] >= 0.5
    assert sum(r["windows"] for r in h["recordings"]) == 20 - 2  # history out of the votes
    assert h["windows_scored"] == 10 - 2
    # as the model stands too: the history's windows set the alarm and are scored by
    # nothing, as the board drops them from its test set
    assert stands["windows_scored"] == 10 and stands["classes_scored"] == 2
    assert summary["history_windows_left_out"] == 2 and "history_windows_left_out" not in stands
    assert summary["windows_scored"] == 10 - 2 and summary["classes_scored"] == 2
    assert sum(r["windows"] for r in summary["recordings"]) == 20 - 2
    keep = ~mask & (np.asarray(cols["condition"]) != "unknown")
    truth = (np.asarray(cols["condition"])[keep] != "healthy").astype(int)
    called = (np.asarray(cols["predicted"])[keep] == "defective").astype(int)
    from brsbench.models.tasks import balanced_accuracy

    assert summary["balanced_accuracy"] == pytest.approx(balanced_accuracy(truth, called))
    # the history against the other 18 windows, from the probabilities alone
    from brsbench.models.sim2real import history_auroc

    assert h["auroc_against_target"] == history_auroc(full[mask], full[~mask], 0)
    from brsbench.cli.predict import main as predict_main

    predict_main([f"model={model}", f"data_dir={mine}", f"out_dir={tmp_path / 'pred'}",
                  "history_recordings=[1]"])
    out = capsys.readouterr().out
    assert "Under the history threshold (recordings [1]" in out
    assert ("(2 windows of the history, which set its alarm, are marked history and left out "
            "of the votes and the scores, as the board leaves them out)") in out
    assert "of one labelled class" not in out
    assert (f"(the history's AUROC against them, healthy against the rest, a detection "
            f"figure read with no label of theirs: {h['auroc_against_target']:.3f})") in out
    t = pq.read_table(tmp_path / "pred" / "predictions.parquet").to_pandas()
    assert t.history.sum() == 2 and "predicted_history" in t
    # a machine with its healthy history and no labelled fault: the score is said for what
    # it is, the share of healthy windows called healthy
    (tmp_path / "healthy_only").mkdir()
    only = tmp_path / "healthy_only" / "mine"
    import_recordings(**_recordings(tmp_path / "healthy_only", [(1, "healthy", 0.0),
                                                                (3, "unknown", None)]),
                      out_dir=str(only))
    _, one = predict_dataset(model, str(only), history_recordings=[1])
    assert one["classes_scored"] == 1 and one["history"]["classes_scored"] == 1
    assert one["windows_scored"] == 3 and one["history"]["windows_scored"] == 3
    predict_main([f"model={model}", f"data_dir={only}", f"out_dir={tmp_path / 'pred1'}",
                  "history_recordings=[1]"])
    out = capsys.readouterr().out
    assert out.count("over 3 (of one labelled class: the share of its windows called that "
                     "class") == 2
    with pytest.raises(ValueError, match=r"history_recordings.*recording 9 is not in it"):
        predict_dataset(model, str(mine), history_recordings=[9])
    with pytest.raises(ValueError, match=r"history_fraction.*set only with history_recordings"):
        predict_dataset(model, str(mine), history_fraction=0.3)
    with pytest.raises(ValueError, match=r"history_recordings.*a real import.*no recording"):
        predict_dataset(model, synth, history_recordings=[1])


def test_predict_says_why_it_gives_no_envelope_reading():
    """Beside the votes and the history's votes: a recording of impacts at BPFO carries the
    outer race's family; one of one window is too short to say (none, marked); one whose
    lines lie past the spectrum has none, and the note names it, the others read; 2,048-sample
    windows (5.9 Hz bins) get a note that the lines want longer windows; without the
    frequency columns nothing is read, and the note says which."""
    from brsbench.models.persist import _envelopes

    rng = np.random.default_rng(0)
    n = 8192
    t = np.arange(6 * n) / FS
    tau = np.arange(120) / FS
    ring = np.exp(-tau / 0.002) * np.sin(2 * np.pi * 3300.0 * tau)
    hits = np.zeros(t.size)
    hits[(np.arange(0, t[-1], 1 / 107.4) * FS).astype(int)] = 1.0
    x = (0.3 * rng.standard_normal(t.size) + np.convolve(hits, ring)[:t.size]).reshape(6, 1, n)
    recording = np.array([1, 1, 1, 1, 2, 3])
    labels = {"sample_rate_hz": np.full(6, FS), "bpfo_hz": np.array([107.4] * 5 + [2000.0]),
              "bpfi_hz": np.full(6, 162.2), "fb_hz": np.full(6, 141.2)}
    votes = [{"recording": r, "vote": "outer"} for r in (1, 2, 3)]
    summary = {"recordings": votes, "history": {"recordings": [dict(votes[0])]}}
    _envelopes(summary, x, labels, recording)
    one, two, three = summary["recordings"]
    assert one["envelope"] == "outer" and one["envelope_db"]["outer"] > 20.0
    # the check beside it: on the lines no other family shares, the same family, and the
    # others' readings freed of the lines BPFO shares (3 BPFO with 2 BPFI)
    assert one["envelope_unshared"] == "outer" and one["envelope_unshared_db"]["outer"] > 15.0
    assert one["envelope_unshared_db"]["inner"] < one["envelope_db"]["inner"] - 3.0
    assert summary["history"]["recordings"][0]["envelope"] == "outer"
    assert summary["history"]["recordings"][0]["envelope_unshared"] == "outer"
    assert two["envelope"] == "none" and two["envelope_short"] is True
    assert "envelope" not in three
    assert summary["envelope_note"].startswith("recording 3: the outer family's harmonic 3")
    short = {"recordings": [{"recording": 1}]}
    _envelopes(short, x[:3, :, :2048], {k: v[:3] for k, v in labels.items()}, recording[:3])
    assert "2048-sample windows give 5.9 Hz bins" in short["envelope_note"]
    # a bearing whose every BPFO line another family shares (BPFI = BPFO): the default
    # reading kept, the unshared one named in the note
    same = {**labels, "bpfi_hz": labels["bpfo_hz"].copy()}
    alike = {"recordings": [{"recording": 1}], "history": {"recordings": [{"recording": 1}]}}
    _envelopes(alike, x[:4], {k: v[:4] for k, v in same.items()}, recording[:4])
    (kept,) = alike["recordings"]
    assert kept["envelope"] in ("outer", "inner") and kept["envelope_db"]["outer"] > 20.0
    assert "envelope_unshared" not in kept and "envelope" in alike["history"]["recordings"][0]
    assert alike["envelope_note"].startswith("recording 1, on unshared lines: the outer "
                                             "family at 107.4 Hz has no line")
    del labels["bpfo_hz"]
    bare = {"recordings": [{"recording": 1}]}
    _envelopes(bare, x, labels, recording)
    assert bare["envelope_note"].startswith(
        "no envelope reading: this dataset has no label columns ['bpfo_hz']")
    assert "envelope" not in bare["recordings"][0]


def test_the_votes_table_shows_the_envelope_and_a_recording_too_short(capsys):
    from brsbench.cli.predict import _votes

    shares = {"healthy": 0.5, "defective": 0.5}
    _votes([{"recording": 1, "true": None, "windows": 9, "shares": shares, "vote": "healthy",
             "envelope": "outer"},
            {"recording": 2, "true": "healthy", "windows": 1, "shares": shares,
             "vote": "defective", "envelope": "none", "envelope_short": True,
             "envelope_unshared": "ball"},
            {"recording": 3, "true": None, "windows": 9, "shares": shares, "vote": "healthy",
             "envelope": "inner", "envelope_unshared": "outer"},
            {"recording": 4, "true": None, "windows": 9, "shares": shares, "vote": "healthy",
             "envelope": "inner", "envelope_unshared": "inner"}],
           ["healthy", "defective"])
    out = capsys.readouterr().out.splitlines()
    assert out[0].endswith("| vote | envelope carries |")
    assert out[2] == "| 1 | - | 9 | 0.50 | 0.50 | healthy | outer |"
    assert out[3] == "| 2 | healthy | 1 | 0.50 | 0.50 | defective | none (too short) |"
    # where the lines no other family shares carry another family, the cell says so
    assert out[4] == "| 3 | - | 9 | 0.50 | 0.50 | healthy | inner (unshared lines: outer) |"
    assert out[5] == "| 4 | - | 9 | 0.50 | 0.50 | healthy | inner |"


def test_a_file_name_stays_in_its_cell_of_the_card():
    """A pipe splits a markdown table even in code; a backtick ends a code span: the card's
    file cell keeps both inside it."""
    from brsbench.datasets.importer import _cell

    assert _cell("97.mat") == "`97.mat`"
    assert _cell("a|b.npz") == "`a\\|b.npz`"
    assert _cell("c`d.npz") == "``c`d.npz``"
    assert _cell("`e.npz") == "`` `e.npz ``"
    row = f"| 0 | {_cell('a|b`c.npz')} | healthy |"
    assert len(re.split(r"(?<!\\)\|", row)) == 5  # four cells, each pipe inside escaped
    assert _cell("e\nf.npz") == "`e\\nf.npz`" and "\n" not in _cell("g\r\nh.npz")
