"""scripts/signatures.py: what each recording of an import carries, the envelope bound, and a
board's recall by what its recordings carry (docs/model.md section 23)."""

import json
import re

import numpy as np
import pandas as pd
import pytest

from scriptload import load_script

FS = 12000.0
RPM = 1797.0
#: (condition, the rate its impacts repeat at: a key of characteristic_frequencies or None);
#: the fourth, a ball fault that rings at BPFI, as CWRU's 222 does
RECORDINGS = [("healthy", None), ("outer_race", "bpfo"), ("inner_race", "bpfi"),
              ("ball", "bpfi"), ("ball", "bsf"), ("unknown", "bpfo")]


def _impacts(rate_hz, n, rng):
    x = 0.3 * rng.standard_normal(n)
    if rate_hz:
        tau = np.arange(int(0.01 * FS)) / FS
        pulse = np.exp(-tau / 0.002) * np.sin(2 * np.pi * 3300.0 * tau)
        hits = np.zeros(n)
        hits[(np.arange(0, n / FS, 1.0 / rate_hz) * FS).astype(int)] = 1.0
        x += np.convolve(hits, pulse)[:n]
    return x


@pytest.fixture(scope="module")
def lined(tmp_path_factory):
    """A real import (brsbench-import of npz files, 8,192-sample windows) of the six
    recordings above, on the 6205 at 1,797 rpm."""
    from brsbench.datasets.importer import import_recordings
    from brsbench.generator import characteristic_frequencies

    tmp = tmp_path_factory.mktemp("signatures")
    fr = characteristic_frequencies("6205", RPM)
    rng = np.random.default_rng(4)
    rows = []
    for i, (cond, key) in enumerate(RECORDINGS):
        np.savez(tmp / f"r{i}.npz", acc=_impacts(fr[key] if key else 0.0, 4 * 8192, rng))
        rows.append(dict(path=f"r{i}.npz", variable="acc", sample_rate_hz=FS, rpm=RPM,
                         bearing="6205", condition=cond,
                         defect_mm="" if cond == "unknown" else
                         (0.0 if cond == "healthy" else 0.5)))
    pd.DataFrame(rows).to_csv(tmp / "t.csv", index=False)
    import_recordings(source="files", src_dir=str(tmp), table=str(tmp / "t.csv"),
                      out_dir=str(tmp / "real"), channel="acc_y4", window=8192,
                      sample_rate_hz=FS, progress=False)
    return tmp


def test_each_recording_is_read_and_the_bound_is_scored(lined, capsys):
    mod = load_script("signatures")
    out = lined / "report" / "sig.md"
    assert mod.main([str(lined / "real"), "--out", str(out)]) == 0
    text = out.read_text()
    assert text == capsys.readouterr().out
    # by class: the healthy carries none, the races their own, one ball inner, one ball ball
    assert "| healthy | 0 | 0 | 0 | 1 | 1 |" in text
    assert "| ball | 0 | 1 | 1 | 0 | 2 |" in text
    assert "| inner | 0 | 1 | 0 | 0 | 1 |" in text
    assert "| outer | 1 | 0 | 0 | 0 | 1 |" in text
    assert "| unknown | 1 | 0 | 0 | 0 | 1 |" in text
    # the ball ringing at BPFI is called inner: ball's recall 0.5, the rest 1 -> 0.875
    assert "balanced accuracy **0.875** (healthy 1.00, ball 0.50, inner 1.00, outer 1.00)" \
        in text
    assert "line reader (those carrying none called healthy): 0.875" in text
    rec = [ln for ln in text.splitlines() if ln.startswith("| 3 | ball |")]
    m = re.search(r"\| inner \| (\d+\.\d\d) \| 4 \| inner \| "
                  r"(-?\d+\.\d) / (-?\d+\.\d) / (-?\d+\.\d) \|$", rec[0]) if rec else None
    assert len(rec) == 1 and m, rec
    assert float(m[1]) > 10.0  # impacts at BPFI: their family far above the next
    # read on every harmonic, BPFI's 2nd lifts BPFO's 3rd (they share a search) and outer
    # reads some 9 dB; on the lines no other family shares, within 4 dB of its floor
    outer_every = float(rec[0].split("|")[5])
    assert outer_every > 6.0 and float(m[2]) < 4.0 and float(m[3]) > 15.0
    # the unshared reading's own section: the same counts here, and its bound
    alone = text.split("## Read on the lines no other family shares")[1].split("## ")[0]
    assert "| ball | 0 | 1 | 1 | 0 | 2 |" in alone and "**0.875**" in alone
    assert "## Every line" not in text


def test_every_line_of_named_recordings_is_tabulated_with_what_it_shares(lined, capsys):
    """--lines: each named recording's lines, harmonics 1-6 of each comb, its height and the
    other families' lines within its search (3 BPFO and 2 BPFI on the 6205); a recording the
    import does not hold, or a list that is not of numbers, is refused by name."""
    mod = load_script("signatures")
    assert mod.main([str(lined / "real"), "--lines", "3,5"]) == 0
    text = capsys.readouterr().out
    table = text.split("## Every line of 3, 5")[1]
    rows = [ln for ln in table.splitlines() if ln.startswith("| ") and "k=" in ln]
    assert len(rows) == 4 * 6
    row = {ln.split(" | ")[0][2:]: ln.split(" | ") for ln in rows}
    assert row["outer k=3"][-1] == "inner 2 |" and row["inner k=2"][-1] == "outer 3 |"
    assert row["inner k=1"][-1] == "- |"
    # a shared line is marked in each recording's cell, an unshared one is not
    assert row["outer k=3"][2].endswith("*") and row["outer k=3"][4].endswith("*")
    assert not row["inner k=1"][2].endswith("*")
    # recording 3 rings at BPFI: its first harmonic stands far out, 5 BPFO does not
    assert float(row["inner k=1"][2]) > 15.0 and float(row["outer k=5"][2]) < 6.0
    for bad, match in (("3,999", "--lines 999: no such recording"),
                       ("3;5", "give recording numbers separated by commas"),
                       ("", "give recording numbers separated by commas"),
                       ("3_0", "give recording numbers separated by commas")):
        assert mod.main([str(lined / "real"), "--lines", bad]) == 2
        assert match in capsys.readouterr().err


def _board(root, model, recordings, y, pred, lined=None, **record):
    """A board's diagnose run of ``model`` (seed 0): its predictions and its record, scored on
    the import ``lined`` (its manifest's hash), with ``record``'s fields over the defaults."""
    from brsbench.datasets.read import read_manifest
    from brsbench.models.data import rows_hash
    from brsbench.models.tasks import DIAGNOSE_CLASSES, balanced_accuracy

    d = root / model
    d.mkdir(parents=True)
    p = np.full((len(y), 4), 0.1)
    p[np.arange(len(y)), pred] = 0.7
    keys = {"sim_id": recordings, "window_index": np.arange(len(y)),
            "snr_db": np.full(len(y), np.nan)}
    t = {**keys, "recording": recordings, "y_true": y,
         **{f"p_{c}": p[:, i] for i, c in enumerate(DIAGNOSE_CLASSES)}}
    pd.DataFrame(t).to_parquet(d / "seed0.predictions.parquet")
    real = read_manifest(str(lined / "real"))[1]["dataset_hash"] if lined else "x"
    rec = {"model": model, "task": "diagnose", "split": "sim2real", "seed": 0,
           "metrics": {"balanced_accuracy": balanced_accuracy(y, pred)},
           "class_names": list(DIAGNOSE_CLASSES),
           "dataset": {"dataset_hash": "synthetic"}, "test_dataset": {"dataset_hash": real},
           "predictions": "seed0.predictions.parquet", "git_commit": "61571ef" + "0" * 33,
           "test_rows_hash": rows_hash(keys),
           "sim2real": {"model": {"balanced_accuracy": balanced_accuracy(y, pred)},
                        "validation": {"balanced_accuracy": 0.61}}, **record}
    (d / "seed0.json").write_text(json.dumps(rec))


def test_a_board_is_read_by_what_its_recordings_carry(lined, tmp_path, capsys):
    """A crafted board: model m calls every window of recordings 0-2 right, the ball ringing
    at BPFI (3) inner, the ball ringing at BSF (4) ball; its recall on faulty windows in
    recordings carrying their own family (1, 2, 4): 1.00, carrying another's (3): 0.00."""
    mod = load_script("signatures")
    recs = np.repeat([0, 1, 2, 3, 4], 4)
    y = np.repeat([0, 3, 2, 1, 1], 4)
    pred = np.repeat([0, 3, 2, 2, 1], 4)
    _board(tmp_path / "b", "m", recs, y, pred, lined)
    assert mod.main([str(lined / "real"), "--board", str(tmp_path / "b")]) == 0
    text = capsys.readouterr().out
    # its record's validation score; every window of a recording that carries a family (1-4)
    # called by it: agreement 1.00, read without any label
    assert "| m | 1 | 0.88 | 1.00 | 0.00 | - | 0.61 | 1.00 |" in text
    assert "carrying own (3)" in text and "carrying another (1)" in text
    assert "The runs' records name the commit 61571ef;" in text
    assert ("Spearman): agreement with the envelope -; rig-shift validation -." in text)


def test_the_label_free_readings_are_ranked_against_the_real_score():
    """Spearman's rank correlation, by hand: the agreement orders three models as their real
    scores do (1.00); validation's ranks [1, 2, 3] against the real [3, 1, 2] (-0.50); a
    model without a validation score is left out of that one, and two left are too few."""
    mod = load_script("signatures")
    scores = [(0.9, 0.5, 0.8), (0.5, 0.6, 0.4), (0.7, 0.7, 0.6)]
    assert mod.rank_line(scores) == ("Rank correlation with the real balanced accuracy "
                                     "(Spearman): agreement with the envelope 1.00 (3 models); "
                                     "rig-shift validation -0.50 (3 models).")
    scores[0] = (0.9, float("nan"), 0.8)
    assert mod.rank_line(scores).endswith("rig-shift validation -.")


@pytest.mark.parametrize("change, match", [
    ({"y_true": [0, 3, 2, -1, 1]}, "y_true must be diagnose classes 0-3"),
    ({"y_true": [0.5, 3, 2, 1, 1]}, "column y_true must hold integers"),
    ({"recording": ["a", "1", "2", "3", "4"]}, "column recording must hold integers"),
    ({"p_ball": ["x"] * 5}, "column p_ball is not numeric"),
    ({"p_ball": [float("nan")] * 5}, "not finite numbers in"),
    ({"record": {"task": "detect"}}, "a detect / sim2real run"),
    ({"record": {"test_dataset": {"dataset_hash": "other"}}}, "scored on the dataset other"),
    ({"record": {"class_names": ["healthy", "ball"]}}, "not the diagnose task's"),
    ({"record": {"seed": "zero"}}, "seed must be a int"),
    ({"record": {"predictions": "gone.parquet"}}, "no predictions file beside it"),
    ({"record": {"test_dataset": "x"}}, "test_dataset must be a mapping"),
    ({"record": {"test_rows_hash": "0" * 16}}, "not its record's test_rows_hash"),
    ({"record": {"metrics": {"balanced_accuracy": 0.99}}}, "its record says 0.990000"),
    ({"sim_id": [0, 0, 2, 3, 4], "window_index": [0, 0, 2, 3, 4]}, "1 windows appear twice"),
    ({"p_ball": [float("nan")] * 5}, "not finite numbers in"),
])
def test_a_hostile_board_run_is_refused_by_name(lined, tmp_path, capsys, change, match):
    """A board's files are someone else's: a record of another task or another import, a
    predictions table with classes out of range, fractional or text ids, probabilities that
    are not numbers; each refused with the file named, nothing printed as a report."""
    mod = load_script("signatures")
    cols = {"recording": [0, 1, 2, 3, 4], "y_true": [0, 3, 2, 1, 1]}
    _board(tmp_path / "b", "m", np.array(cols["recording"]), np.array(cols["y_true"]),
           np.array([0, 3, 2, 2, 1]), lined, **change.pop("record", {}))
    if change:
        path = tmp_path / "b" / "m" / "seed0.predictions.parquet"
        t = pd.read_parquet(path)
        for k, v in change.items():
            t[k] = v
        t.to_parquet(path)
    assert mod.main([str(lined / "real"), "--board", str(tmp_path / "b")]) == 2
    out = capsys.readouterr()
    assert re.search(match, out.err) and out.out == ""


def test_a_synthetic_set_is_read_simulation_by_simulation(lined, tmp_path, capsys):
    """--synthetic counts a generated set's simulations alike: the generator's 0.3 mm inner-
    and outer-race pits on the 6205 at 1,800 rpm carry their own race's family."""
    from tinyset import rig

    synth = rig(tmp_path / "synth", duration_s=0.7, replicates=2,
                defect_location=("ball", "inner", "outer"))
    mod = load_script("signatures")
    assert mod.main([str(lined / "real"), "--synthetic", synth]) == 0
    text = capsys.readouterr().out
    part = text[text.index("## The synthetic set"):text.index("## Each recording")]
    inner = next(ln for ln in part.splitlines() if ln.startswith("| inner |"))
    outer = next(ln for ln in part.splitlines() if ln.startswith("| outer |"))
    assert inner == "| inner | 0 | 2 | 0 | 0 | 2 |" and outer == "| outer | 2 | 0 | 0 | 0 | 2 |"


def test_a_board_of_another_import_or_no_models_is_refused(lined, tmp_path, capsys):
    mod = load_script("signatures")
    _board(tmp_path / "b", "m", np.array([0, 7]), np.array([0, 1]), np.array([0, 1]), lined)
    assert mod.main([str(lined / "real"), "--board", str(tmp_path / "b")]) == 2
    assert "recording 7 (class 1) is not one of DATA_DIR's" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert mod.main([str(lined / "real"), "--board", str(tmp_path / "empty")]) == 2
    assert "no model folder there holds a run" in capsys.readouterr().err
    (tmp_path / "empty" / "m").mkdir()  # a model folder without a run
    assert mod.main([str(lined / "real"), "--board", str(tmp_path / "empty")]) == 2
    assert "no model folder there holds a run" in capsys.readouterr().err
    assert mod.main([str(lined / "real"), "--channel", "3"]) == 2
    assert "--channel 3" in capsys.readouterr().err


def test_lines_marks_each_recordings_own_shares_at_its_speed(tmp_path, capsys):
    """Which lines two families share moves with the speed where a search's bins round
    otherwise (the 6203 at the fan end: 1,797 against 1,730 rpm): each cell's mark is its own
    recording's (``family_lines`` at its speed), and the last column names those of either."""
    from brsbench.analysis.signatures import family_lines
    from brsbench.datasets.importer import import_recordings
    from brsbench.generator import characteristic_frequencies

    rng = np.random.default_rng(1)
    rows = []
    for i, rpm in enumerate((1797.0, 1730.0)):
        fr = characteristic_frequencies("6203", rpm)
        np.savez(tmp_path / f"r{i}.npz", acc=_impacts(fr["bpfi"], 4 * 8192, rng))
        rows.append(dict(path=f"r{i}.npz", variable="acc", sample_rate_hz=FS, rpm=rpm,
                         bearing="6203", condition="inner_race", defect_mm=0.5))
    pd.DataFrame(rows).to_csv(tmp_path / "t.csv", index=False)
    import_recordings(source="files", src_dir=str(tmp_path), table=str(tmp_path / "t.csv"),
                      out_dir=str(tmp_path / "real"), channel="acc_y4", window=8192,
                      sample_rate_hz=FS, progress=False)
    mod = load_script("signatures")
    assert mod.main([str(tmp_path / "real"), "--lines", "0,1"]) == 0
    table = capsys.readouterr().out.split("## Every line of 0, 1")[1]
    got = {ln.split(" | ")[0][2:]: ln.split(" | ") for ln in table.splitlines()
           if ln.startswith("| ") and "k=" in ln}
    differ = 0
    want = []
    for i, rpm in enumerate((1797.0, 1730.0)):
        fr = characteristic_frequencies("6203", rpm)
        x = np.stack([_impacts(0.0, 8192, rng) for _ in range(2)])
        want.append({(f"{q['family']} {'2 BSF, ' if q['comb'] == 2 else ''}k={q['k']}"):
                     bool(q["shared"]) for q in family_lines(
                         x, FS, {k: fr[k] for k in ("bpfo", "bpfi", "bsf")}, harmonics=6)})
    for name, cells in got.items():
        marks = [cells[2].endswith("*"), cells[4].endswith("*")]
        assert marks == [want[0][name], want[1][name]], name
        assert (cells[-1] != "- |") == any(marks), name
        differ += marks[0] != marks[1]
    assert differ >= 1  # the speeds do share different lines: the marks are each one's own


def test_recordings_of_one_known_condition_get_no_balanced_score():
    """A machine's import with its healthy recording labelled and the rest unknown: a score
    balanced over one class is that class's recall, so none is given."""
    mod = load_script("signatures")
    rows = [{"class": "healthy", "carries": "none", "windows": 7},
            {"class": "unknown", "carries": "outer", "windows": 14}]
    said = mod.bound_lines(rows)
    assert "all healthy" in said and "balanced accuracy" not in said
    two = mod.bound_lines(rows + [{"class": "outer", "carries": "outer", "windows": 14}])
    assert "balanced accuracy **1.000** (healthy 1.00, outer 1.00)" in two


def test_a_short_window_is_noted_as_predict_notes_it(tmp_path, capsys):
    from tinyset import real_recordings

    mod = load_script("signatures")
    real = real_recordings(tmp_path, [("healthy", 1.0), ("ball", 1.0)])  # 2,048 samples
    assert mod.main([real]) == 0
    assert ("Note: 2048-sample windows give 5.9 Hz bins: few faults' lines stand out so "
            "(docs/model.md section 23); import (or generate) the windows with window=8192 to "
            "read them.") in capsys.readouterr().out
