"""scripts/sensitivity_table.py: the sim-to-real scores at each randomisation width, read from
the seed-0 records of each width's results (a damaged record refused)."""

import importlib.util
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "sensitivity_table.py"


def _load(name, path):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _script():
    return _load("sensitivity_table", SCRIPT)


#: the leaderboard tests' writer of a sim-to-real record (with its validation score)
_write_s2r = _load("leaderboard_records", Path(__file__).parent / "test_leaderboard.py")._write_s2r


def test_the_table_reads_each_width_and_says_what_is_missing(tmp_path):
    base, results = tmp_path / "base", tmp_path / "sens"
    controls = {"rms": 0.5, "kurtosis": 0.6}
    _write_s2r(base, "knn", 0, 0.90, controls, True, val=0.80)
    _write_s2r(base, "knn", 1, 0.10, controls, True, val=0.10)  # seed 1: not read
    _write_s2r(results / "cwru_w0p5", "knn", 0, 0.70, controls, True, val=0.85)
    _write_s2r(results / "cwru_w1p5", "knn", 0, 0.95, controls, True, val=0.75)
    text = _script().table(str(base), str(results), "cwru", ["0.5", "1.5"])
    assert "| model | task | width 0.5 | width 1 | width 1.5 |" in text
    assert "| knn | detect | 0.70 (0.85) | 0.90 (0.80) | 0.95 (0.75) |" in text
    with pytest.raises(SystemExit, match="cwru_w2"):
        _script().table(str(base), str(results), "cwru", ["2"])
    (results / "cwru_w0p5" / "detect" / "sim2real" / "knn" / "seed0.json").write_text("{")
    with pytest.raises(ValueError, match="seed0.json"):
        _script().table(str(base), str(results), "cwru", ["0.5", "1.5"])
