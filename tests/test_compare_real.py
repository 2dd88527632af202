"""scripts/compare_real.py end to end on the small CWRU preset against the real files."""

import runpy
import sys
from pathlib import Path

import pytest
from realdata import CWRU_DIR, needs_cwru
from scriptload import load_script

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "compare_real.py"


@needs_cwru
def test_compare_real_prints_and_writes_the_table(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["compare_real.py", "--preset", "cwru_small", "--before",
                                      "none", "--fan-end", "cwru_fe_small", "--draws", "3",
                                      "--cwru",
                                      str(CWRU_DIR), "--out", str(tmp_path)])
    try:
        runpy.run_path(str(SCRIPT), run_name="__main__")
    except SystemExit as stop:
        assert stop.code == 0
    out = capsys.readouterr().out
    # --draws sets each preset's draws: 13 classes (healthy, 4 widths on 3 locations) x 3,
    # and the fan end's 4 x 3
    assert "cwru_small: 39 simulations" in out and "cwru_fe_small: 12 simulations" in out
    for words in ("| rms | healthy |", "| kurtosis | 0.014 in |", "| 2BSF line dB | 0.028 in |",
                  "| level re healthy | 0.021 in |", "| kurtosis | inner 0.014 in |",
                  "| share 3-4 kHz | outer 0.021 in |", "Cells in / overlapping / out",
                  "race conditions, every quantity: cwru_small", "paper model",
                  "Median window kurtosis over the ball-defect records: real",
                  "| rms | FE healthy |", "| 2BSF line dB | FE 0.021 in |",
                  "fan-end ball conditions and healthy at the fan end, every quantity: "
                  "fan end: cwru_fe_small", "- real, fan end:"):
        assert words in out, words
    # a fan-end row: the real fan-end files and the fan-end preset, no drive-end source
    row = next(line for line in out.splitlines() if line.startswith("| kurtosis | FE 0.007 in |"))
    assert row.count("[") == 2
    assert "| FE 0.028 in |" not in out  # there is no 0.028 in fan-end file
    # the race rows are the preset's race defects beside the real race faults
    row = next(line for line in out.splitlines() if line.startswith("| rms | outer 0.007 in |"))
    assert row.count("[") == 2 and row.rstrip().endswith("|  |")  # real, preset; no paper model
    assert (tmp_path / "README.md").read_text().startswith("# The `cwru_small` preset")
    assert (tmp_path / "spectra.png").stat().st_size > 10_000
    assert "each preset drawn 3 times (--draws 3)" in out


@pytest.mark.parametrize("draws", ["0", "-4"])
def test_compare_real_refuses_draws_below_one(capsys, draws):
    mod = load_script("compare_real")
    with pytest.raises(SystemExit) as stop:
        mod.main(["--draws", draws, "--cwru", "."])
    assert stop.value.code == 2
    assert f"--draws {draws}: give a whole number of draws of 1 or more" in capsys.readouterr().err


def test_compare_real_refuses_draws_for_a_grid_preset(capsys):
    """``tiny`` sweeps a grid: it has no draws to set, so --draws is refused before anything
    is generated, rather than ignored."""
    mod = load_script("compare_real")
    with pytest.raises(SystemExit) as stop:
        mod.main(["--preset", "tiny", "--before", "none", "--fan-end", "none",
                  "--draws", "7", "--cwru", "."])
    assert stop.value.code == 2
    assert "preset tiny's sweep is a grid (sweep.drawn is empty)" in capsys.readouterr().err
