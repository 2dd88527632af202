"""Does the leaderboard average seeds right, rank, refuse mixed datasets, and plot?"""

import csv
import json
import math
import sys
from pathlib import Path

import pytest

from brsbench.errors import UserError
from brsbench.models.leaderboard import MixedDatasetsError, build, summary_matrix

ROOT = Path(__file__).resolve().parents[2]


def _write(root, model, seed, acc, task="detect", split="iid", dataset_hash="abc"):
    metrics = {"accuracy": acc, "macro_f1": acc - 0.1, "n": 10,
               "accuracy_by_snr": {"-4": acc - 0.2, "0": acc - 0.1, "10": acc, "inf": acc}}
    if task == "detect":
        metrics["auroc"] = acc + 0.05
    else:
        metrics.update(mae_mm=1 - acc, confusion=[[3, 1], [0, 4]])
    rec = {"model": model, "task": task, "split": split, "seed": seed, "metrics": metrics,
           "class_names": ["healthy", "0.3mm"], "train_seconds": 1.0 + seed,
           "inference_seconds": 0.1, "inference_windows_per_second": 100.0,
           "dataset": {"path": "x", "name": "toy", "dataset_hash": dataset_hash, "rows": 10}}
    path = root / task / split / model / f"seed{seed}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(rec))


def test_means_over_two_seeds_and_ranks(tmp_path):
    _write(tmp_path, "a", 0, 0.80)
    _write(tmp_path, "a", 1, 0.90)
    _write(tmp_path, "b", 0, 0.95)
    _write(tmp_path, "b", 1, 0.97)
    _write(tmp_path, "b", 0, 0.6, task="size")
    md, rows, plots = build(str(tmp_path))
    a = next(r for r in rows if r["model"] == "a" and r["task"] == "detect")
    b = next(r for r in rows if r["model"] == "b" and r["task"] == "detect")
    assert a["accuracy"] == pytest.approx(0.85) and a["seeds"] == 2
    assert a["accuracy_std"] == pytest.approx(math.sqrt(0.005))  # sample std of 0.8, 0.9
    assert a["auroc"] == pytest.approx(0.90) and a["train_seconds"] == pytest.approx(1.5)
    assert b["rank"] == 1 and a["rank"] == 2
    assert "| 1 | b | 0.960 ± 0.014 |" in md
    assert (tmp_path / "leaderboard.md").exists() and (tmp_path / "leaderboard.csv").exists()
    names = sorted(p.rsplit("/", 1)[1] for p in plots)
    assert names == ["accuracy_vs_snr_detect_iid.png", "accuracy_vs_snr_size_iid.png",
                     "confusion_size_iid.png"]
    assert (tmp_path / "confusion_size_iid.png").stat().st_size > 1000


def test_mixed_datasets_are_refused(tmp_path):
    _write(tmp_path, "a", 0, 0.8, dataset_hash="one")
    _write(tmp_path, "a", 1, 0.8, dataset_hash="two")
    with pytest.raises(MixedDatasetsError, match="2 datasets"):
        build(str(tmp_path))


def test_empty_results_dir_says_what_to_run(tmp_path):
    with pytest.raises(FileNotFoundError, match="brsbench-bench"):
        build(str(tmp_path))


def _write_s2r(root, model, seed, bacc, controls, beats, val=None, corrected_controls=None):
    _write(root, model, seed, 0.9, split="sim2real")
    path = root / "detect" / "sim2real" / model / f"seed{seed}.json"
    rec = json.loads(path.read_text())
    rec.update(normalize="recording", test_dataset={"name": "cwru", "dataset_hash": "r"},
               sim2real={"model": {"balanced_accuracy": bacc, "auroc": bacc + 0.05},
                         "controls": {k: {"balanced_accuracy": v} for k, v in controls.items()},
                         "beats_controls": beats,
                         "per_recording": {"vote_accuracy": 1.0,
                                           "vote_balanced_accuracy": 1.0, "recordings": []}})
    if val is not None:  # a record with the rig-shift score and the corrections
        rec["sim2real"].update(
            validation={"scheme": "rig_shift", "windows": 40, "balanced_accuracy": val},
            corrected={"val_offsets": {"balanced_accuracy": bacc + 0.02},
                       "em_prior": {"balanced_accuracy": bacc - 0.01}})
    if corrected_controls is not None:  # {control: (val offsets, EM prior)}
        rec["sim2real"]["controls_corrected"] = {
            k: {"val_offsets": {"balanced_accuracy": v}, "em_prior": {"balanced_accuracy": e}}
            for k, (v, e) in corrected_controls.items()}
    path.write_text(json.dumps(rec))


def test_the_board_says_whether_a_corrected_model_beats_its_controls_corrected_alike(tmp_path):
    """Under each correction the model meets the controls under the same correction (the
    largest of them plus the margin, in every seed); a record without them says nothing."""
    _write(tmp_path, "a", 0, 0.8)
    ctl = {"rms": 0.5, "kurtosis": 0.6, "placebo": 0.55}
    # a: corrected 0.94 / 0.91 against corrected controls of at most 0.85 / 0.90
    _write_s2r(tmp_path, "a", 0, 0.92, ctl, True, val=0.8,
               corrected_controls={"rms": (0.85, 0.6), "kurtosis": (0.7, 0.90),
                                   "placebo": (0.6, 0.5)})
    _write_s2r(tmp_path, "a", 1, 0.92, ctl, True, val=0.8,
               corrected_controls={"rms": (0.80, 0.6), "kurtosis": (0.7, 0.80),
                                   "placebo": (0.6, 0.5)})
    _write_s2r(tmp_path, "b", 0, 0.70, ctl, False, val=0.9)  # before the corrected controls
    md, rows, _ = build(str(tmp_path), plots=False)
    a = next(r for r in rows if r["model"] == "a" and r["split"] == "sim2real")
    b = next(r for r in rows if r["model"] == "b" and r["split"] == "sim2real")
    assert a["control_rms_val_offsets"] == pytest.approx(0.825)
    assert a["control_kurtosis_em_prior"] == pytest.approx(0.85)
    assert a["beats_controls_val_offsets"] is True  # 0.94 > 0.85 + 0.05 in both seeds
    assert a["beats_controls_em_prior"] is False  # 0.91 is not above 0.90 + 0.05 in seed 0
    assert b["beats_controls_val_offsets"] is None and b["beats_controls_em_prior"] is None
    assert "| 0.80 | 0.94 | 0.91 | yes / no | 2 |" in md
    assert "| 0.90 | 0.72 | 0.69 | - / - | 1 |" in md
    # written and read back through leaderboard.csv: the README's line says the same
    from brsbench.models.leaderboard import read_board
    sys.path.insert(0, str(ROOT / "scripts"))
    import readme_tables

    back = [r for r in read_board(str(tmp_path / "leaderboard.csv")) if r["split"] == "sim2real"]
    line = readme_tables.corrected_controls_line(back, "detect")
    assert line == ("- detect, the controls corrected alike: under val offsets the RMS control "
                    "reads 0.82, the kurtosis control 0.70; beating every control at the better "
                    "of its two readings (its placebo too): a 0.94; under EM prior the RMS "
                    "control reads 0.60, the kurtosis control 0.85; beating every control at the "
                    "better of its two readings (its placebo too): none.")
    # a correction that lowers a control does not make it easier to beat: c's corrected 0.80
    # is above the corrected kurtosis control (0.40) but not above it as it stands (0.78)
    _write_s2r(tmp_path, "c", 0, 0.78, {"rms": 0.5, "kurtosis": 0.78}, False, val=0.7,
               corrected_controls={"rms": (0.5, 0.5), "kurtosis": (0.40, 0.40)})
    md, rows, _ = build(str(tmp_path), plots=False)
    c = next(r for r in rows if r["model"] == "c" and r["split"] == "sim2real")
    assert c["corrected_val_offsets"] == pytest.approx(0.80)
    assert c["beats_controls_val_offsets"] is False


def test_the_size_table_gives_the_model_s_and_its_placebo_s_macro_f1(tmp_path):
    """The size aim is set in macro-F1: the size table has the model's (its records' test
    macro-F1, over seeds) and its placebo's; a record from before the placebo's was kept
    shows -, and the detect table has neither column."""
    # (model, seed, its macro-F1, its placebo's): a below 0.5 at one seed; b without the
    # placebo's; c above both; d within the margin of its placebo; e at 0.5 exactly
    for model, seed, f1, pf1 in (("a", 0, 0.45, 0.25), ("a", 1, 0.55, 0.35), ("b", 0, None, None),
                                 ("c", 0, 0.6, 0.4), ("c", 1, 0.6, 0.4), ("d", 0, 0.6, 0.58),
                                 ("e", 0, 0.5, 0.3)):
        _write(tmp_path, model, seed, 0.5, task="size", split="sim2real")
        path = tmp_path / "size" / "sim2real" / model / f"seed{seed}.json"
        rec = json.loads(path.read_text())
        placebo = {"balanced_accuracy": 0.33, **({"macro_f1": pf1} if pf1 else {})}
        rec["metrics"]["macro_f1"] = f1 if f1 else 0.2
        rec.update(normalize="recording", test_dataset={"name": "cwru", "dataset_hash": "r"},
                   sim2real={"model": {"balanced_accuracy": 0.5, "macro_f1": f1},
                             "controls": {"rms": {"balanced_accuracy": 0.2},
                                          "placebo": placebo},
                             "beats_controls": True,
                             "per_recording": {"vote_balanced_accuracy": 1.0,
                                               "recordings": []}})
        path.write_text(json.dumps(rec))
    _write_s2r(tmp_path, "a", 0, 0.92, {"rms": 0.5, "kurtosis": 0.6, "placebo": 0.55}, True)
    md, rows, _ = build(str(tmp_path), plots=False)
    a = next(r for r in rows if r["model"] == "a" and r["task"] == "size")
    assert a["control_placebo_macro_f1"] == pytest.approx(0.3)
    size = md[md.index("## size / sim2real"):]
    assert ("placebo | macro-F1 | placebo macro-F1 | the aim in macro-F1 | beats its controls |"
            in size)
    assert "Macro-F1, the size aim's measure" in size
    # a: placebo BA, F1, placebo F1, the aim (0.45 at seed 0: below 0.5)
    assert "| 0.330 | 0.500 ± 0.071 | 0.300 | no | yes |" in size
    assert "| 0.330 | 0.200 | - | - | yes |" in size  # b: no placebo macro-F1 kept
    # c: 0.6 at every seed, its placebo 0.4: the aim met
    assert "| 0.330 | 0.600 ± 0.000 | 0.400 | yes | yes |" in size
    verdict = {r["model"]: r["size_aim_macro_f1"] for r in rows if r["task"] == "size"}
    assert verdict == {"a": False, "b": None, "c": True, "d": False, "e": True}
    table = [ln for ln in size.split("\n\n")[2].splitlines() if ln.startswith("|")]
    assert len({ln.count("|") for ln in table}) == 1 and len(table) == 2 + 5  # aligned
    detect = md[md.index("## detect / sim2real"):md.index("## size / sim2real")]
    assert "macro-F1" not in detect.split("\n\n")[2]  # the table's header


def test_the_sim2real_column_ranks_by_real_balanced_accuracy_and_names_its_controls(tmp_path):
    _write(tmp_path, "a", 0, 0.8)
    _write_s2r(tmp_path, "a", 0, 0.92, {"rms": 0.5, "kurtosis": 0.6, "placebo": 0.55}, True)
    _write_s2r(tmp_path, "a", 1, 0.90, {"rms": 0.5, "kurtosis": 0.6, "placebo": 0.55}, True)
    _write_s2r(tmp_path, "b", 0, 0.70, {"rms": 0.75, "kurtosis": 0.6}, False)
    md, rows, _ = build(str(tmp_path), plots=False)
    a = next(r for r in rows if r["model"] == "a" and r["split"] == "sim2real")
    b = next(r for r in rows if r["model"] == "b" and r["split"] == "sim2real")
    assert a["rank"] == 1 and b["rank"] == 2
    assert a["real_balanced_accuracy"] == pytest.approx(0.91) and a["beats_controls"]
    assert math.isnan(b["control_placebo"]) and not b["beats_controls"]
    assert "## detect / sim2real: trained on synthetic, tested on `cwru`" in md
    assert ("| 1 | a | 0.910 ± 0.014 | - | 0.960 ± 0.014 | 0.500 | 0.600 | 0.550 | yes | 1.00 "
            "| - | - | - | - / - | 2 |") in md  # no saved predictions here: no interval; records
    # from before the validation score: no pick
    assert "| 2 | b | 0.700 | - | 0.750 | 0.750 | 0.600 | - | **no** |" in md
    assert "0.70 (not above its controls)" in md  # the summary matrix says so too
    assert "(pick)" not in md and "The rule's pick" not in md


def test_the_board_names_the_pick_by_validation_and_its_real_gap(tmp_path):
    """The pick reads the validation score only: b validates best and is picked, though a
    is the real best; the sentence says both, and each correction has its column."""
    _write(tmp_path, "a", 0, 0.8)
    _write_s2r(tmp_path, "a", 0, 0.92, {"rms": 0.5, "kurtosis": 0.6}, True, val=0.80)
    _write_s2r(tmp_path, "a", 1, 0.90, {"rms": 0.5, "kurtosis": 0.6}, True, val=0.84)
    _write_s2r(tmp_path, "b", 0, 0.70, {"rms": 0.75, "kurtosis": 0.6}, False, val=0.90)
    md, rows, _ = build(str(tmp_path), plots=False)
    a = next(r for r in rows if r["model"] == "a" and r["split"] == "sim2real")
    assert a["validation_balanced_accuracy"] == pytest.approx(0.82)
    assert a["corrected_val_offsets"] == pytest.approx(0.93)
    assert a["corrected_em_prior"] == pytest.approx(0.90)
    assert "| 2 | b (pick) | 0.700 |" in md and "| 1 | a |" in md
    assert "| 0.82 | 0.93 | 0.90 | - / - | 2 |" in md
    assert ("The rule's pick (the highest rig_shift validation balanced accuracy, 0.90; no real "
            "label read): **b**, real 0.70; the real best is a at 0.91 (0.21 above the pick)."
            ) in md
    # a tie on validation is broken by the model's name, never by its real score
    _write_s2r(tmp_path, "c", 0, 0.99, {"rms": 0.5, "kurtosis": 0.6}, True, val=0.90)
    md, rows, _ = build(str(tmp_path), plots=False)
    assert "**b** (tied on validation with c: the first by name), real 0.70" in md


def test_intervals_and_paired_comparisons_from_saved_predictions(tmp_path, tiny_dir):
    """Fixed test sets: every model and seed is scored on the same rows (one hash); the board
    gives each entry a bootstrap interval over test simulations and says whether a paired
    bootstrap can tell it from the best."""
    from brsbench.models import benchmark
    from brsbench.models.classical import make_logreg, make_majority, make_random_forest

    recs = []
    for name, make in (("rf", lambda s: make_random_forest(n_estimators=30, seed=s)),
                       ("logreg", lambda s: make_logreg(seed=s)),
                       ("majority", lambda s: make_majority(seed=s))):
        for seed in (0, 1):
            recs.append(benchmark.run(name, make(seed), data_dir=tiny_dir,
                                      results_dir=str(tmp_path), task="size", split="iid",
                                      seed=seed))
    assert len({r["test_rows_hash"] for r in recs}) == 1  # the split ignores the model seed
    assert all((tmp_path / "size" / "iid" / r["model"] / f"seed{r['seed']}.predictions.parquet"
                ).exists() for r in recs)
    for r in recs:
        lo, hi = r["metrics"]["ci95"]["macro_f1"]
        assert lo <= r["metrics"]["macro_f1"] <= hi
    md, rows, _ = build(str(tmp_path), plots=False)
    best = next(r for r in rows if r["rank"] == 1)
    assert best["tied_with_best"] and best["ci_lo"] <= best["macro_f1"] <= best["ci_hi"]
    for r in rows:
        if r["rank"] > 1:
            assert r["diff_lo"] <= r["diff_hi"] and isinstance(r["tied_with_best"], bool)
            assert r["tied_with_best"] == (r["diff_lo"] <= 0 <= r["diff_hi"])
    maj = next(r for r in rows if r["model"] == "majority")
    assert not maj["tied_with_best"]  # a constant answer is told apart from the best
    assert "| best |" in md and ("worse [" in md or "not distinguishable [" in md)
    with open(tmp_path / "runs.csv", newline="") as f:
        runs = list(csv.DictReader(f))
    assert len(runs) == len(recs) == 6  # one row per result, with its scores and provenance
    for rec in recs:
        row = next(x for x in runs if x["model"] == rec["model"] and int(x["seed"]) == rec["seed"])
        assert float(row["macro_f1"]) == pytest.approx(rec["metrics"]["macro_f1"])
        assert [float(row["macro_f1_lo"]), float(row["macro_f1_hi"])] == pytest.approx(
            rec["metrics"]["ci95"]["macro_f1"])
        assert row["test_rows_hash"] == rec["test_rows_hash"] and row["n_train_of"] == ""
    with_ci = summary_matrix(rows, intervals=True)
    line = next(x for x in with_ci if x.startswith("| majority |"))
    assert f"[{maj['ci_lo']:.2f}, {maj['ci_hi']:.2f}]" in line
    assert "[" not in next(x for x in summary_matrix(rows) if x.startswith("| majority |"))


@pytest.mark.parametrize("part, value", [("validation", "high"),
                                          ("validation", {"balanced_accuracy": 0.8,
                                                          "adapted": "yes"}),
                                          ("validation", {"balanced_accuracy": 0.8,
                                                          "adapted": True,
                                                          "adapted_part": ["test"]}),
                                          ("corrected", {"em_prior": {"balanced_accuracy": "x"}}),
                                          ("controls", {"placebo": {"balanced_accuracy": 0.5,
                                                                    "macro_f1": "0.4"}}),
                                          ("controls", [0.5]),
                                          ("controls_corrected", {"rms": [0.5]}),
                                          ("controls_corrected",
                                           {"rms": {"val_offsets": {"balanced_accuracy": "x"}}}),
                                          ("corrected", {"history": {
                                              "balanced_accuracy": 0.9,
                                              "auroc_against_target": 1.5}}),
                                          ("corrected", {"history": {
                                              "balanced_accuracy": 0.9,
                                              "auroc_against_target": 0.9,
                                              "auroc_windows": [20]}}),
                                          ("controls_corrected", {"rms": {"history": {
                                              "auroc_against_target": "0.9"}}}),
                                          ("history", [97]),
                                          ("history", {"test_windows_dropped": "4"}),
                                          ("history", {"test_windows_dropped": 4,
                                                       "recordings": 97}),
                                          ("history", {"test_windows_dropped": 4,
                                                       "fraction": 7}),
                                          ("history", {"test_windows_dropped": 4,
                                                       "named_by": ["x"]})])
def test_a_damaged_sim2real_part_is_refused_by_name(tmp_path, part, value):
    _write_s2r(tmp_path, "a", 0, 0.9, {"rms": 0.5}, True, val=0.8)
    path = tmp_path / "detect" / "sim2real" / "a" / "seed0.json"
    rec = json.loads(path.read_text())
    rec["sim2real"][part] = value
    path.write_text(json.dumps(rec))
    with pytest.raises(UserError, match=f"seed0.json: sim2real.{part}"):
        build(str(tmp_path), plots=False)


def test_across_draws_picks_by_mean_validation_and_refuses_another_real_set():
    """A board per draw of the simulations: per model its real score per draw, on how many it
    beats its controls, and the pick by mean validation (no real label read); a model
    missing from a board is left out; boards of two real sets are refused."""
    from brsbench.models.leaderboard import across_draws

    def row(model, real, val, beats, test="cwru_fe_real"):
        return {"split": "sim2real", "task": "detect", "model": model, "test_dataset": test,
                "test_recordings": "12 defective, 1 healthy", "real_balanced_accuracy": real,
                "validation_balanced_accuracy": val, "beats_controls": beats}

    boards = [[row("a", 0.97, 0.60, True), row("b", 0.90, 0.70, True), row("c", 0.5, 0.9, False)],
              [row("a", 0.30, 0.50, False), row("b", 0.92, 0.66, True)],
              [row("a", 0.99, 0.70, True), row("b", 0.88, 0.68, False)]]
    rows, pick = across_draws(boards, "detect")
    assert [r["model"] for r in rows] == ["a", "b"]  # c is on one board only
    b = rows[1]
    assert b["real"] == [0.90, 0.92, 0.88] and b["beats"] == 2
    assert b["validation_mean"] == pytest.approx(0.68)
    assert pick == ("The pick across the 3 draws (the highest mean rig-shift validation, 0.68; "
                    "no real label read): **b**, real 0.90 / 0.92 / 0.88 (mean 0.90), beating "
                    "its controls on 2 of 3 — the best real mean.")
    boards[2][0] = row("a", 0.99, 0.97, True)  # a now validates best on average, b is better
    _, pick = across_draws(boards, "detect")
    assert "**a**, real 0.97 / 0.30 / 0.99 (mean 0.75)" in pick
    assert "the best real mean is b's, 0.90 (0.15 above)" in pick
    # a board of no validation score (None) or no beats_controls column: read, not a crash
    bare = [[{k: v for k, v in row("a", 0.9, None, True).items() if k != "beats_controls"}],
            [row("a", 0.8, 0.6, True)]]
    rows, pick = across_draws(bare, "detect")
    assert rows[0]["beats_per"] == [False, True] and pick == ""  # no mean validation
    # the label-free corrections per draw: read where a board has them, NaN where not
    boards[0][1].update(corrected_val_offsets=0.95, beats_controls_val_offsets=True,
                        corrected_em_prior=0.40, beats_controls_em_prior=False)
    boards[2][1].update(corrected_val_offsets=0.91, beats_controls_val_offsets=True)
    rows, _ = across_draws(boards, "detect")
    b = rows[1]
    assert b["corrected"]["val_offsets"][0] == 0.95 and b["corrected"]["val_offsets"][2] == 0.91
    assert math.isnan(b["corrected"]["val_offsets"][1])
    assert b["beats_corrected"] == {"val_offsets": 2, "em_prior": 0, "history": 0}
    boards[1] = [row("a", 0.3, 0.5, False, test="other"), row("b", 0.9, 0.6, True, "other")]
    with pytest.raises(UserError, match="different real sets"):
        across_draws(boards, "detect")


def test_the_history_pick_across_draws_reads_the_mean_history_auroc():
    """Across draws with a named history: the highest mean history's AUROC (every draw's
    finite), its scores under the history threshold per draw and on how many it beats its
    controls so, beside the best mean under it; none off detect or without the figure."""
    from brsbench.models.leaderboard import across_draws, history_pick_across_draws

    def row(model, hauc, hist, beats, val=0.6):
        return {"split": "sim2real", "task": "detect", "model": model, "test_dataset": "cwru",
                "real_balanced_accuracy": 0.7, "validation_balanced_accuracy": val,
                "beats_controls": False, "history_auroc": hauc, "corrected_history": hist,
                "beats_controls_history": beats}

    boards = [[row("a", 0.99, 0.95, True), row("b", 0.90, 0.97, True, val=0.9),
               row("c", 0.999, 0.99, True)],
              [row("a", 0.97, 0.93, True), row("b", 0.92, 0.99, True),
               row("c", math.nan, 0.99, True)],
              [row("a", 0.98, 0.90, False), row("b", 0.91, 0.98, False),
               row("c", 0.999, 0.99, True)]]
    rows, _ = across_draws(boards, "detect")
    a = next(r for r in rows if r["model"] == "a")
    assert a["history_auroc"] == [0.99, 0.97, 0.98]
    said = history_pick_across_draws(rows, "detect")
    # c lacks the figure on draw 1: no candidate, however high elsewhere
    assert said == ("The history's pick across the 3 draws (the highest mean history's AUROC, "
                    "0.980; no label read): **a**, real under the history "
                    "threshold 0.95 / 0.93 / 0.90 (mean 0.93), beating its controls corrected "
                    "alike on 2 of 3; the best mean under it is c's, 0.99 (0.06 above).")
    assert history_pick_across_draws(rows, "diagnose") == ""
    # the draws script prints it under the rig-shift pick, the figure per draw in a column
    sys.path.insert(0, str(ROOT / "scripts"))
    import draws_board

    out = draws_board.table(boards, "detect")
    assert said in out and out.index(said) == out.index(across_draws(boards, "detect")[1]) + 1
    head = next(x for x in out if x.startswith("| model | val offsets"))
    assert head.endswith("| history's AUROC per draw |")
    at = out.index(head)
    assert len({x.count("|") for x in out[at:] if x.startswith("|")}) == 1  # every row a cell
    # the pick's history-threshold score missing on a draw: said, not silently dropped
    rows2 = [dict(r, corrected={**r["corrected"], "history": [0.95, math.nan, 0.9]})
             if r["model"] == "a" else r for r in across_draws(boards, "detect")[0]]
    assert "holds no score of it under the history threshold" in history_pick_across_draws(
        rows2, "detect")
    assert [x for x in out if x.startswith("| a |")][-1].endswith("| 0.990 / 0.970 / 0.980 |")
    boards[1] = [dict(r, history_auroc=math.nan) for r in boards[1]]  # a draw without it
    assert "cannot be named: no model has the history's AUROC on every draw" in \
        history_pick_across_draws(across_draws(boards, "detect")[0], "detect")
    for b in boards:
        for r in b:
            r["history_auroc"] = math.nan
    assert history_pick_across_draws(across_draws(boards, "detect")[0], "detect") == ""
    # joining two boards of one draw: a figure missing as None or as NaN is the same
    assert draws_board._said(None) == draws_board._said(math.nan) == draws_board._said("")
    assert draws_board._said(0.5) == "0.5"


def test_the_draws_script_prints_each_task_and_its_pick(tmp_path, capsys):
    sys.path.insert(0, str(ROOT / "scripts"))
    import draws_board

    for d, (a, b) in enumerate([(0.92, 0.70), (0.50, 0.80)]):
        root = tmp_path / f"draw{d}"
        _write(root, "a", 0, 0.8)
        _write_s2r(root, "a", 0, a, {"rms": 0.5, "kurtosis": 0.6}, a > 0.7, val=0.8)
        _write_s2r(root, "b", 0, b, {"rms": 0.5, "kurtosis": 0.6}, b > 0.7, val=0.7)
        build(str(root), plots=False)
    out = tmp_path / "draws.md"
    assert draws_board.main([str(tmp_path / "draw0"), str(tmp_path / "draw1" /
                                                         "leaderboard.csv"),
                             "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert text.startswith("## detect") and text.strip() == out.read_text().strip()
    assert "| a | 0.92 * | 0.50 | 0.71 | 1 of 2 | 0.80 / 0.80 | 0.80 |" in text
    # the corrected readings per draw, from each record's corrections (no control corrected
    # alike on these boards: no star)
    assert "Corrected without a real label, per draw" in text
    assert "| a | 0.94 / 0.52 | 0 of 2 | 0.91 / 0.49 | 0 of 2 |" in text
    assert "**a**, real 0.92 / 0.50 (mean 0.71)" in text and "b's, 0.75 (0.04 above)" in text
    assert draws_board.main([str(tmp_path / "nowhere")]) == 2
    # a damaged board is refused by name, never a traceback
    (tmp_path / "bin.csv").write_bytes(b"\xff\xfe\x00garbage")
    assert draws_board.main([str(tmp_path / "draw0"), str(tmp_path / "bin.csv")]) == 2
    assert "bin.csv: cannot be read as a leaderboard.csv" in capsys.readouterr().err
    with open(tmp_path / "draw1" / "leaderboard.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        if r["split"] == "sim2real":
            r["real_balanced_accuracy"] = "high"
    with open(tmp_path / "bad.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    assert draws_board.main([str(tmp_path / "draw0"), str(tmp_path / "bad.csv")]) == 2
    assert "holds real_balanced_accuracy 'high'" in capsys.readouterr().err


def test_two_boards_of_one_draw_join_where_they_agree(tmp_path, capsys):
    """``a+b``: a model run later on a draw, in its own folder, joins that draw's board; a
    model on both is read once, and refused by name where the two boards' scores differ."""
    sys.path.insert(0, str(ROOT / "scripts"))
    import draws_board

    controls = {"rms": 0.5, "kurtosis": 0.6}
    for d, (a, c) in enumerate([(0.92, 0.60), (0.50, 0.90)]):
        first, later = tmp_path / f"draw{d}", tmp_path / f"draw{d}_c"
        _write_s2r(first, "a", 0, a, controls, a > 0.7, val=0.8)
        _write_s2r(later, "a", 0, a, controls, a > 0.7, val=0.8)  # the same run again
        _write_s2r(later, "c", 0, c, controls, c > 0.7, val=0.9)
        build(str(first), plots=False)
        build(str(later), plots=False)
    joined = [f"{tmp_path / f'draw{d}'}+{tmp_path / f'draw{d}_c'}" for d in (0, 1)]
    assert draws_board.main(joined) == 0
    text = capsys.readouterr().out
    assert "| a | 0.92 * | 0.50 | 0.71 | 1 of 2 |" in text
    assert "| c | 0.60 | 0.90 * | 0.75 | 1 of 2 | 0.90 / 0.90 | 0.90 |" in text
    assert "**c**" in text  # the pick across the joined draws
    _write_s2r(tmp_path / "draw1_c", "a", 0, 0.55, controls, False, val=0.8)
    build(str(tmp_path / "draw1_c"), plots=False)
    assert draws_board.main(joined) == 2
    err = capsys.readouterr().err
    assert (f"model 'a' (detect) reads real_balanced_accuracy 0.5 on {tmp_path / 'draw1'} "
            f"and 0.55 on {tmp_path / 'draw1_c'}") in err
    # a board that shares no model with its draw's is not known to be of that draw
    _write_s2r(tmp_path / "lone", "c", 0, 0.7, controls, True, val=0.9)
    build(str(tmp_path / "lone"), plots=False)
    assert draws_board.main([f"{tmp_path / 'draw0'}+{tmp_path / 'lone'}"]) == 2
    assert "shares no model with the boards before it" in capsys.readouterr().err
    assert draws_board.main([f"{tmp_path / 'draw0'}+"]) == 2
    assert "an empty board in the join" in capsys.readouterr().err
    # a folder whose name holds '+' is one board
    plus = tmp_path / "run+1"
    _write_s2r(plus, "a", 0, 0.92, controls, True, val=0.8)
    build(str(plus), plots=False)
    assert draws_board.main([str(plus)]) == 0


def _with_history(root, model, seed, real_hist, auroc, beats=None, real_auroc=None,
                  iforest=None):
    """A sim-to-real record given a named history: its score under the history threshold,
    its history's AUROC against the machine's other windows (None: a record from before it)
    and its controls under that threshold, low or high enough for ``beats`` (each control's
    own figure 0.6); ``iforest``: the history's IsolationForest's score, a one-class
    control."""
    path = root / "detect" / "sim2real" / model / f"seed{seed}.json"
    rec = json.loads(path.read_text())
    s = rec["sim2real"]
    h = {"balanced_accuracy": real_hist, "offsets": [0.0, 0.0], "percentile": 99.0}
    if auroc is not None:
        h["auroc_against_target"], h["auroc_windows"] = auroc, 20
    s["corrected"]["history"] = h
    ctl = 0.5 if beats else real_hist
    s["controls_corrected"] = {k: {"val_offsets": {"balanced_accuracy": 0.5},
                                   "em_prior": {"balanced_accuracy": 0.5},
                                   "history": {"balanced_accuracy": ctl,
                                               "auroc_against_target": 0.6}}
                               for k in ("rms", "kurtosis")}
    s["history"] = {"named_by": "split.history_recordings", "recordings": [97],
                    "fraction": 0.5, "test_windows_dropped": 4}
    if iforest is not None:
        s["controls"]["history_iforest"] = {"balanced_accuracy": iforest, "auroc": 0.9}
    if real_auroc is not None:
        s["model"]["auroc"] = real_auroc
    path.write_text(json.dumps(rec))


def test_the_history_pick_reads_the_history_s_auroc_and_names_the_real_best(tmp_path):
    """With a named history, detect gains a second pick: the highest AUROC of the history
    against the machine's other windows (mean over seeds), its decision at the history
    threshold; it reads no real score (c, the real best under the threshold, is not picked),
    a model with a seed lacking the figure is not a candidate, and the board says where the
    pick stands against the real best and how the figure ranks the models."""
    _write(tmp_path, "a", 0, 0.8)
    ctl = {"rms": 0.5, "kurtosis": 0.6}
    for model, seed, val in (("a", 0, 0.9), ("a", 1, 0.9), ("b", 0, 0.7), ("c", 0, 0.6),
                             ("d", 0, 0.5), ("d", 1, 0.5)):
        _write_s2r(tmp_path, model, seed, 0.7, ctl, False, val=val)
    _with_history(tmp_path, "a", 0, 0.80, 0.90, real_auroc=0.90)
    _with_history(tmp_path, "a", 1, 0.80, 0.92, real_auroc=0.92)
    _with_history(tmp_path, "b", 0, 0.90, 0.95, beats=True, real_auroc=0.97, iforest=0.80)
    _with_history(tmp_path, "c", 0, 0.95, 0.80, real_auroc=0.99)  # the real AUROC's best
    _with_history(tmp_path, "d", 0, 0.99, None)  # a seed before the figure, one after it:
    _with_history(tmp_path, "d", 1, 0.99, 0.99)  # never the pick
    md, rows, _ = build(str(tmp_path), plots=False)
    by = {r["model"]: r for r in rows if r["split"] == "sim2real"}
    assert by["a"]["history_auroc"] == pytest.approx(0.91)
    assert math.isnan(by["d"]["history_auroc"])
    assert by["b"]["control_kurtosis_history_auroc"] == pytest.approx(0.6)
    from brsbench.models.leaderboard import history_pick, history_pick_summary, pick

    rs = list(by.values())
    assert history_pick(rs)["model"] == "b" and pick(rs)["model"] == "a"
    assert "| b (history pick) |" in md and "a (pick) |" in md
    lines = md.splitlines()
    start = lines.index(next(x for x in lines if x.startswith("| rank | model | balanced")))
    from itertools import takewhile

    table = list(takewhile(lambda x: x.startswith("|"), lines[start:]))
    assert "history's AUROC" in table[0]
    assert len({x.count("|") for x in table}) == 1  # every row a cell for every column
    said = history_pick_summary(rs)
    # the nearest control is the one-class IsolationForest (0.80 over the kurtosis control's
    # 0.60), which b beats by the margin
    assert ("**b**, real 0.90 under the history threshold (0.70 as it stands), beating every "
            "control corrected alike by the margin, the one-class ones among them (the control "
            "nearest it: the history's IsolationForest, 0.80 at seed 0); the real best under it "
            "is d at 0.99 (0.09 above the pick).") in said
    # at the seed where a control stands nearest: a's seed 1 (its kurtosis control 0.79
    # under the threshold, against a's 0.80) rather than seed 0 (0.70)
    from brsbench.models.leaderboard import _closest_control

    recs = [json.loads((tmp_path / "detect" / "sim2real" / "a" / f"seed{k}.json").read_text())
            for k in (0, 1)]
    for k, (rms, kurt) in enumerate(((0.70, 0.70), (0.70, 0.79))):
        cc = recs[k]["sim2real"]["controls_corrected"]
        cc["rms"]["history"]["balanced_accuracy"] = rms
        cc["kurtosis"]["history"]["balanced_accuracy"] = kurt
    assert _closest_control([r["sim2real"] for r in recs], "history") == ("kurtosis", 0.79, 1)
    # nothing where _beats_corrected says nothing (a control's corrected reading missing)
    del recs[0]["sim2real"]["controls_corrected"]["rms"]["history"]["balanced_accuracy"]
    assert _closest_control([r["sim2real"] for r in recs], "history") is None
    # a figure from records before its window count (read on the task's windows), or seeds
    # of two counts: no figure
    for k, n in ((0, 20), (1, 21)):
        path = tmp_path / "detect" / "sim2real" / "a" / f"seed{k}.json"
        rec = json.loads(path.read_text())
        rec["sim2real"]["corrected"]["history"]["auroc_windows"] = n
        path.write_text(json.dumps(rec))
    _, rows, _ = build(str(tmp_path), plots=False)
    assert math.isnan(next(r for r in rows if r["model"] == "a" and r["split"] == "sim2real")[
        "history_auroc"])
    assert ("The controls' figures beside it: the RMS control 0.600, the kurtosis control "
            "0.600.") in said
    # c parts the history worst and has the best real AUROC: the pick read neither score
    assert "ranks the 3 models against their real AUROC with Spearman's -0.50" in said
    assert said in md
    # a verdict read back from leaderboard.csv is NaN where the record said None
    assert "not on record" in history_pick_summary(
        [{**r, "beats_controls_history": math.nan} for r in rs])
    # a tie on the figure goes to the first by name, never to the real score
    tied = [{**r, "history_auroc": 0.95} if r["model"] in ("b", "c") else r for r in rs]
    assert history_pick(tied)["model"] == "b"
    assert history_pick([r for r in tied if r["model"] != "b"] + [{**by["b"], "model": "e",
                         "history_auroc": 0.95}])["model"] == "c"
    # no history figure anywhere: no second pick, no column
    for model, seed in (("a", 0), ("a", 1), ("b", 0), ("c", 0)):
        _with_history(tmp_path, model, seed, 0.8, None)
    md, rows, _ = build(str(tmp_path), plots=False)
    assert "history pick" not in md and "history's AUROC" not in md
    # a detector is picked so, never a diagnosis: the figure reads healthy against the rest
    assert history_pick([{**by["b"], "task": "diagnose"}]) is None


def test_a_board_scored_on_one_class_names_no_real_best(tmp_path):
    """A user with a healthy history and no labelled fault: the real windows scored are the
    history recording's others, of one class. Balanced accuracy there is the share called
    healthy; the caption says so, and neither pick is set against a "real best"."""
    from brsbench.models.leaderboard import (SINGLE_CLASS_PHRASE, across_draws,
                                             history_pick_across_draws, history_pick_summary,
                                             pick_summary)
    from brsbench.models.leaderboard import single_class_test as one_class

    _write(tmp_path, "a", 0, 0.8)
    ctl = {"rms": 0.5, "kurtosis": 0.6}
    for model, val, real in (("a", 0.9, 0.8), ("b", 0.7, 1.0)):
        _write_s2r(tmp_path, model, 0, real, ctl, False, val=val)
        path = tmp_path / "detect" / "sim2real" / model / "seed0.json"
        rec = json.loads(path.read_text())
        rec["sim2real"]["per_recording"]["recordings"] = [
            {"recording": 0, "true": "healthy", "vote": "healthy", "windows": 15,
             "shares": {"healthy": real, "defective": 1 - real}}]
        path.write_text(json.dumps(rec))
    md, rows, _ = build(str(tmp_path), plots=False)
    rs = [r for r in rows if r["split"] == "sim2real"]
    assert one_class(rs) and SINGLE_CLASS_PHRASE in md
    said = pick_summary(rs)
    assert said.endswith("**a**, real 0.80 on windows of one class (no real best is named).")
    assert "the real best" not in said and said in md
    hist = [{**r, "history_auroc": h, "corrected_history": c, "beats_controls_history": False}
            for r, h, c in zip(sorted(rs, key=lambda r: r["model"]), (0.95, 0.90), (0.9, 1.0))]
    assert "on windows of one class (no real best is named)." in history_pick_summary(hist)
    assert "real best under it" not in history_pick_summary(hist)
    # two classes, or a row read back without its recordings: the comparison as before
    two = [{**r, "test_recordings": "1 healthy, 19 defective"} for r in rs]
    assert not one_class(two) and "the real best is b at 1.00 (0.20 above the pick)" in \
        pick_summary(two)
    assert not one_class([{**r, "test_recordings": math.nan} for r in rs])
    assert not one_class([])
    assert not one_class([rs[0], two[1]])  # one row of two classes: the board has a best
    assert one_class([{**r, "test_recordings": "1 healthy, 3 unknown"} for r in rs])
    # the matrix at the top bolds no best in that column
    assert "**0.80" not in md and "**1.00" not in md
    # nor do the draws: two boards of one class
    rows, said = across_draws([rs, rs], "detect")
    assert said.endswith("on windows of one class (no best real mean is named).")
    drawn = [{**r, "history_auroc": 0.9, "corrected_history": 0.95,
              "beats_controls_history": False} for r in rs]
    rows, _ = across_draws([drawn, drawn], "detect")
    assert history_pick_across_draws(rows, "detect").endswith(
        "on windows of one class (no best mean under it is named).")


def test_a_board_of_two_classes_reads_as_before(tmp_path):
    """The one-class wording appears only where a column is of one class: a board scored on
    both classes keeps its caption, so a committed board rebuilds to the same bytes."""
    _write(tmp_path, "a", 0, 0.8)
    _write_s2r(tmp_path, "a", 0, 0.8, {"rms": 0.5, "kurtosis": 0.6}, True, val=0.9)
    md, _, _ = build(str(tmp_path), plots=False)
    assert ("cannot tell from it.\n" in md and "one class" not in md)
