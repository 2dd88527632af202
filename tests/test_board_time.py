"""scripts/board_time.py: a board's time per model, task and split, from its runs.csv."""

import importlib.util
from pathlib import Path

import pandas as pd
import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "board_time.py"


def _script():
    spec = importlib.util.spec_from_file_location("board_time", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_breakdown_sums_training_and_inference_per_model(tmp_path, capsys):
    runs = pd.DataFrame({"model": ["a", "a", "b"], "task": ["detect", "size", "detect"],
                         "split": ["iid"] * 3, "train_seconds": [10.0, 20.0, 60.0],
                         "n_test": [100, 100, 300], "inference_windows_per_second": [10.0, 10.0,
                                                                                     10.0]})
    t = _script().breakdown(runs, "model")
    assert list(t.index) == ["b", "a"]
    assert t.loc["a", "total_s"] == pytest.approx(50.0) and t.loc["b", "infer_s"] == 30.0
    assert t.share.sum() == pytest.approx(1.0)
    runs.to_csv(tmp_path / "runs.csv", index=False)
    assert _script().main([str(tmp_path / "runs.csv")]) == 0
    out = capsys.readouterr().out
    assert "3 runs, 2.3 min" in out and "| b | 1 | 1.0 | 0.5 | 64 % |" in out
    assert _script().main([str(SCRIPT)]) == 2  # not a CSV
    pd.DataFrame({"model": ["a"]}).to_csv(tmp_path / "other.csv", index=False)
    assert _script().main([str(tmp_path / "other.csv")]) == 2  # a CSV without the columns
    assert "no column 'task'" in capsys.readouterr().err
