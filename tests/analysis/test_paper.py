"""Do the paper's figure 4 and table 2 come out of the simulator as the paper reports them?"""

import csv

import pytest

from brsbench.cli.paper import main as paper_main
from brsbench.analysis.paper import PAPER_TABLE2, figure4, figure4_rows, table2


def test_table2_peaks_sit_on_the_formulas_and_near_the_experiment():
    rows = {r["frequency"]: r for r in table2(duration_s=1.0)}
    assert list(rows) == ["fs", "fc", "fb"]
    for key, r in rows.items():
        assert abs(r["simulated_hz"] - r["theory_hz"]) < 0.5  # half a 1-Hz bin
        # the paper's experiment: within 0.5 % (fs 100.22, fc 43.15, fb 674.03 Hz)
        assert abs(r["simulated_vs_experiment_pct"]) < 0.5
        assert r["paper_experiment_hz"] == {"fs": 100.22, "fc": 43.15, "fb": 674.03}[key]
    assert rows["fc"]["theory_hz"] == pytest.approx(43.003, abs=1e-3)
    assert rows["fb"]["theory_hz"] == pytest.approx(676.71, abs=1e-2)
    assert rows["fb"]["paper_simulation_hz"] == 671.49 and rows["fs"]["paper_simulation_hz"] is None
    assert rows["fc"]["paper_theory_hz"] == 42.36 and PAPER_TABLE2["fb"]["theory"] == 673.63
    # the percentages are the simulated line against the paper's experiment
    for key, r in rows.items():
        want = 100.0 * (r["simulated_hz"] / r["paper_experiment_hz"] - 1.0)
        assert r["simulated_vs_experiment_pct"] == pytest.approx(want, abs=1e-9)


def test_figure4_response_grows_with_defect_size():
    rows = figure4_rows(figure4(duration_s=0.5))
    assert [r["defect_mm"] for r in rows] == [0.15, 0.3, 0.6]
    for a, b in zip(rows, rows[1:]):  # the paper's conclusion 2
        assert a["rms"] < b["rms"] and a["env_fb"] < b["env_fb"] and a["peak"] < b["peak"]
    for r in rows:
        assert r["kurtosis"] > 10 and r["fb_prominence"] > 10
        assert abs(r["fb_found_hz"] - r["fb_theory_hz"]) < 2.0  # 2-Hz bins at 0.5 s


def test_paper_command_writes_the_files(tmp_path, capsys):
    paper_main(["--out", str(tmp_path), "--duration", "0.25", "--table-duration", "0.5"])
    out = capsys.readouterr().out
    assert "Table 2 (6000 rpm)" in out and "| fb |" in out
    assert (tmp_path / "figure4.png").read_bytes()[:4] == b"\x89PNG"
    with open(tmp_path / "table2.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["frequency"] for r in rows] == ["fs", "fc", "fb"]
    assert "| 0.6 |" in (tmp_path / "figure4.md").read_text()


def test_paper_command_refuses_a_short_record(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        paper_main(["--out", str(tmp_path), "--duration", "0.01"])
    assert exc.value.code == 2 and "duration_s" in capsys.readouterr().err
