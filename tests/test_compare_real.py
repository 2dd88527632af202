"""scripts/compare_real.py end to end on the small CWRU preset against the real files."""

import runpy
import sys
from pathlib import Path

from realdata import CWRU_DIR, needs_cwru

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "compare_real.py"


@needs_cwru
def test_compare_real_prints_and_writes_the_table(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["compare_real.py", "--preset", "cwru_small", "--cwru",
                                      str(CWRU_DIR), "--out", str(tmp_path)])
    try:
        runpy.run_path(str(SCRIPT), run_name="__main__")
    except SystemExit as stop:
        assert stop.code == 0
    out = capsys.readouterr().out
    for words in ("| rms | healthy |", "| kurtosis | 0.014 in |", "| 2BSF line dB | 0.028 in |",
                  "Cells in / overlapping / out", "rig preset", "paper model"):
        assert words in out, words
    assert (tmp_path / "README.md").read_text().startswith("# The `cwru_small` preset")
    assert (tmp_path / "spectra.png").stat().st_size > 10_000
