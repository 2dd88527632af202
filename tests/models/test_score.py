"""brsbench-score: a split's fixed test windows exported by their keys, and predictions made
elsewhere scored into the same results JSON as brsbench-bench writes."""

import json

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from brsbench.cli.score import main as score_main
from brsbench.models import benchmark
from brsbench.models.classical import make_random_forest


def _bench(tiny_dir, tmp_path):
    rec = benchmark.run("rf", make_random_forest(n_estimators=20), data_dir=tiny_dir,
                        results_dir=str(tmp_path / "bench"), task="size", split="iid", seed=0)
    preds = pq.read_table(tmp_path / "bench" / "size" / "iid" / "rf" /
                          rec["predictions"]).to_pandas()
    return rec, preds


def test_keys_are_the_benchs_test_windows_and_scoring_its_predictions_gives_its_metrics(
        tiny_dir, tmp_path, capsys):
    rec, preds = _bench(tiny_dir, tmp_path)
    score_main(["keys", tiny_dir, "--task", "size", "--split", "iid",
                "--out", str(tmp_path / "keys.csv")])
    keys = pd.read_csv(tmp_path / "keys.csv")
    info = json.loads((tmp_path / "keys.csv.json").read_text())
    assert len(keys) == rec["n_test"] and info["test_rows_hash"] == rec["test_rows_hash"]
    assert info["content_hash"] == rec["dataset"]["content_hash"]
    # someone else's predictions: the bench's own, in shuffled order, in a CSV
    out = preds.drop(columns=["y_true"]).sample(frac=1.0, random_state=0)
    out["content_hash"] = info["content_hash"]
    out.to_csv(tmp_path / "pred.csv", index=False)
    score_main(["score", str(tmp_path / "pred.csv"), tiny_dir, "--task", "size", "--split",
                "iid", "--model", "outside", "--results-dir", str(tmp_path / "bench")])
    scored = json.loads((tmp_path / "bench" / "size" / "iid" / "outside" / "seed0.json")
                        .read_text())
    for key in ("accuracy", "macro_f1", "balanced_accuracy", "mae_mm"):
        assert scored["metrics"][key] == pytest.approx(rec["metrics"][key]), key
    assert scored["metrics"]["confusion"] == rec["metrics"]["confusion"]
    for key, (lo, hi) in rec["metrics"]["ci95"].items():
        assert scored["metrics"]["ci95"][key] == pytest.approx([lo, hi]), key
    assert scored["test_rows_hash"] == rec["test_rows_hash"]
    from brsbench.models.leaderboard import build

    md, rows, _ = build(str(tmp_path / "bench"), plots=False)
    assert {r["model"] for r in rows} == {"rf", "outside"}  # it joins the board


@pytest.mark.parametrize("change, match", [
    (lambda d: d.iloc[1:], r"1 test windows are missing"),
    (lambda d: pd.concat([d, d.iloc[:1]]), r"appear twice"),
    (lambda d: d.assign(content_hash="0123456789abcdef"), r"made for dataset content"),
    (lambda d: d.drop(columns=["p_healthy"]), r"columns \['p_healthy'\] are missing"),
    (lambda d: d.assign(sim_id=d.sim_id + 1000), r"are not test windows"),
])
def test_predictions_that_do_not_cover_the_test_set_are_refused(change, match, tiny_dir,
                                                                 tmp_path):
    rec, preds = _bench(tiny_dir, tmp_path)
    out = preds.drop(columns=["y_true"]).assign(content_hash=rec["dataset"]["content_hash"])
    change(out).to_csv(tmp_path / "bad.csv", index=False)
    with pytest.raises(SystemExit) as stop:
        score_main(["score", str(tmp_path / "bad.csv"), tiny_dir, "--task", "size",
                    "--model", "x", "--results-dir", str(tmp_path / "r")])
    assert stop.value.code == 2
    assert not (tmp_path / "r").exists()


def test_refusal_messages_name_the_problem(tiny_dir, tmp_path, capsys):
    rec, preds = _bench(tiny_dir, tmp_path)
    preds.drop(columns=["y_true"]).iloc[1:].assign(
        content_hash=rec["dataset"]["content_hash"]).to_csv(tmp_path / "bad.csv", index=False)
    with pytest.raises(SystemExit):
        score_main(["score", str(tmp_path / "bad.csv"), tiny_dir, "--task", "size",
                    "--model", "x", "--results-dir", str(tmp_path / "r")])
    err = capsys.readouterr().err
    assert "1 test windows are missing" in err and "predict exactly the exported keys" in err
