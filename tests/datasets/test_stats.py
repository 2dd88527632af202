"""Did the generated signals' statistics drift? The golden summary of the ``tiny`` preset.

``tests/golden/tiny_stats.json`` is ``brsbench-stats summarize`` of ``brsbench-generate
dataset=tiny`` (remake it with those two commands when a generator change is meant to move
the signals, and say why in the commit). The tolerances are ``brsbench.datasets.stats.
TOLERANCES``; why they hold across machines: a dataset is a deterministic function of its
config, the noise is bit-identical on every platform (numpy's generators are), and what a
machine's round-off can change is bounded by what a change of the integrator changes, since
both act through the integrator's error control. Halving the integrator's tolerances used at
most 1.4 % of the RMS tolerance and 14 % of the envelope lines' on this preset (measured, and
re-checked by ``test_an_integrator_perturbation_passes``); a 5 % change of the bearing damping
exceeds the RMS tolerance three times over (``test_a_slight_physics_change_is_flagged``).
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from tinyset import TINY, tiny

from brsbench.cli.stats import main as stats_main
from brsbench.datasets import load_windows, open_dataset
from brsbench.datasets.stats import (STATS, TOLERANCES, compare, drift_table, generators_line,
                                     load_summary, summarize, write_summary)
from brsbench.analysis.spectra import time_statistics

GOLDEN = Path(__file__).parents[1] / "golden" / "tiny_stats.json"


@pytest.fixture(scope="module")
def tiny_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("stats") / "tiny"
    tiny(d)
    return d


def test_regenerated_tiny_matches_the_golden_summary(tiny_dir):
    golden = load_summary(str(GOLDEN))
    current = summarize(str(tiny_dir))
    drift = compare(golden, current)
    assert drift == [], drift_table(drift)
    # the golden file was made by the YAML preset, the test's dataset from Python: same rows
    assert golden["dataset"]["dataset_hash"] == current["dataset"]["dataset_hash"]
    # and by this generator (re-baselined in a commit of its own whenever the kernel moves)
    assert golden["dataset"]["generator_version"] == current["dataset"]["generator_version"]


def test_a_comparison_names_the_generators_of_both_sides():
    a = {"dataset": {"generator_version": "0.2.0"}}
    b = {"dataset": {"generator_version": "0.3.0"}}
    assert generators_line(a, a) == "both written by brsbench 0.2.0"
    line = generators_line(a, b)
    assert "different generators" in line and "0.2.0" in line and "0.3.0" in line
    # a summary that does not say (or says it in a shape it should not): named, not a crash
    assert "brsbench unknown" in generators_line({"dataset": None}, b)


def test_a_slight_physics_change_is_flagged(tmp_path, capsys):
    changed = tmp_path / "damped"
    tiny(changed, rotor={"c_n": 525.0})  # bearing damping +5 %
    drift = compare(load_summary(str(GOLDEN)), summarize(str(changed)))
    stats = {d["statistic"] for d in drift}
    assert "rms" in stats and len(drift) >= 10
    with pytest.raises(SystemExit) as exc:
        stats_main(["compare", str(GOLDEN), str(changed)])
    assert exc.value.code == 1
    out = capsys.readouterr().out
    assert "| rms |" in out and "acc_" in out


def test_an_unchanged_rerun_passes_the_command(tiny_dir, capsys):
    stats_main(["compare", str(GOLDEN), str(tiny_dir)])  # returns: exit status 0
    assert "no drift" in capsys.readouterr().out


def test_an_integrator_perturbation_passes(tmp_path):
    # a larger perturbation of the kind a machine's round-off makes: the same equations,
    # integrated at half the tolerances
    d = tmp_path / "tighter"
    tiny(d, integrator={"rtol": 5e-9, "atol_disp_m": 5e-13, "atol_vel_m_s": 5e-10})
    drift = compare(load_summary(str(GOLDEN)), summarize(str(d)))
    assert drift == [], drift_table(drift)


def test_summary_matches_the_windows(tiny_dir):
    s = summarize(str(tiny_dir))
    assert len(s["groups"]) == 2 * 4 * 2  # speeds x defect sizes x SNRs
    X, labels = load_windows(str(tiny_dir))
    lab = labels.to_pydict()
    g = next(g for g in s["groups"] if g["condition"] == {
        "speed_rpm": 4000.0, "defect_mm": 0.3, "clearance_um": 1.0, "snr_db": "inf"})
    rows = [i for i in range(len(X)) if lab["speed_rpm"][i] == 4000.0 and
            lab["defect_mm"][i] == 0.3 and math.isinf(lab["snr_db"][i])]
    assert g["windows"] == len(rows) == 2 and g["simulations"] == 1
    st = time_statistics(X[rows, 1])  # acc_y4
    ch = g["channels"]["acc_y4"]
    assert ch["rms"]["mean"] == pytest.approx(st["rms"].mean(), rel=1e-12)
    assert ch["kurtosis"]["std"] == pytest.approx(st["kurtosis"].std(), rel=1e-9)
    assert sum(10 ** v for v in ch["band_share_log10"]) == pytest.approx(1.0, abs=1e-6)
    # physics: a clean defective record's envelope peaks at fb, within a bin of the formula
    assert abs(ch["fb_peak_hz"] - g["lines_hz"]["fb"]) < s["bin_hz"]
    assert ch["kurtosis"]["mean"] > 6 and ch["fb_prominence"] > 10
    healthy = next(h for h in s["groups"] if h["key"] == g["key"].replace("defect_mm=0.3",
                                                                          "defect_mm=0"))
    assert healthy["channels"]["acc_y4"]["env_fb"] < 0.1 * ch["env_fb"]


def test_compare_names_missing_groups_and_layouts(tiny_dir):
    s = summarize(str(tiny_dir))
    fewer = json.loads(json.dumps(s))
    fewer["groups"] = fewer["groups"][1:]
    drift = compare(s, fewer)
    assert [d["statistic"] for d in drift] == ["group"] and drift[0]["current"] == "absent"
    other = dict(s, window=1024)
    assert compare(s, other)[0]["statistic"] == "layout"
    moved = json.loads(json.dumps(s))
    ch = moved["groups"][0]["channels"]["acc_x4"]
    ch["rms"]["mean"] *= 1 + 2 * TOLERANCES["rms"][0]
    d = compare(s, moved)
    assert len(d) == 1 and d[0]["statistic"] == "rms" and d[0]["channel"] == "acc_x4"


def test_dataset_card_and_stats_file(tiny_dir):
    card = (tiny_dir / "README.md").read_text()
    assert "## Signal statistics" in card and "acc_y4 kurtosis" in card
    beside = json.loads((tiny_dir / STATS).read_text())
    assert compare(beside, summarize(str(tiny_dir))) == []
    open_dataset(str(tiny_dir))  # the extra file does not disturb the reader


def test_summarize_command_writes_json(tiny_dir, tmp_path, capsys):
    out = tmp_path / "s.json"
    stats_main(["summarize", str(tiny_dir), "--out", str(out)])
    assert "16 groups" in capsys.readouterr().out
    assert load_summary(str(out))["dataset"]["rows"] == 32
    write_summary(load_summary(str(out)), str(out))  # round trip
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_bad_baseline_is_named(tmp_path, capsys):
    bad = tmp_path / "x.json"
    bad.write_text('{"format": "something else"}')
    with pytest.raises(SystemExit) as exc:
        stats_main(["compare", str(bad), str(bad)])
    assert exc.value.code == 2 and "not a brsbench-stats summary" in capsys.readouterr().err


def test_golden_is_the_tiny_preset():
    golden = load_summary(str(GOLDEN))
    assert golden["dataset"]["name"] == TINY["name"]
    assert sorted({g["condition"]["speed_rpm"] for g in golden["groups"]}) == \
        TINY["sweep"]["speed_rpm"]
    assert np.isfinite([g["channels"]["acc_x4"]["rms"]["mean"] for g in golden["groups"]]).all()


def test_thread_count_does_not_change_the_summary(tiny_dir):
    from brsbench.datasets.read import read_manifest
    from brsbench.datasets.stats import summarize_shards

    loc, manifest = read_manifest(str(tiny_dir))
    one = json.dumps(summarize_shards(loc, manifest, n_threads=1))
    assert one == json.dumps(summarize_shards(loc, manifest, n_threads=2))


def test_drawn_axes_are_not_groups(tmp_path):
    d = tmp_path / "lhs"
    tiny(d, sweep={"speed_rpm": [3000.0, 7000.0], "drawn": ["speed_rpm"], "n_draws": 3,
                   "defect_mm": [0.0, 0.3], "snr_db": [float("inf")]})
    s = summarize(str(d))
    assert s["group_by"] == ["defect_mm", "clearance_um", "snr_db"]
    assert len(s["groups"]) == 2 and {g["simulations"] for g in s["groups"]} == {3}
    for g in s["groups"]:
        ch = g["channels"]["acc_y4"]
        assert g["lines_hz"] is None and ch["fb_peak_hz"] is None  # three speeds pooled
        assert np.isfinite(ch["env_fb"]) and ch["env_fb"] > 0
    assert compare(s, s) == []
    assert "| 0.3 | inf |" in (d / "README.md").read_text()


def test_stats_can_be_skipped(tmp_path):
    d = tmp_path / "nostats"
    tiny(d, stats=False)
    assert not (d / STATS).exists()
    assert "## Signal statistics" not in (d / "README.md").read_text()
    with pytest.raises(ValueError, match="stats must be true or false, got 'maybe'"):
        tiny(tmp_path / "bad", stats="maybe")


@pytest.mark.parametrize("damage, words", [
    (lambda text, d: text[:len(text) // 2], "not JSON"),
    (lambda text, d: "[1, 2]", "a JSON list"),
    (lambda text, d: json.dumps({**d, "groups": [{**d["groups"][0], "channels": {}}]}),
     "groups[0].channels.acc_x4 is missing"),
    (lambda text, d: json.dumps({**d, "groups": [
        {**d["groups"][0], "channels": {c: {k: v for k, v in s.items() if k != "rms"}
                                        for c, s in d["groups"][0]["channels"].items()}}]}),
     ".rms.mean is missing"),
    (lambda text, d: json.dumps({**d, "window": "2048"}), "window is missing or not a number"),
])
def test_a_damaged_baseline_is_one_line_naming_its_field(tmp_path, capsys, damage, words):
    text = GOLDEN.read_text()
    bad = tmp_path / "x.json"
    bad.write_text(damage(text, json.loads(text)))
    with pytest.raises(SystemExit) as exc:
        stats_main(["compare", str(bad), str(GOLDEN)])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "Traceback" not in err and words in err, err
    assert err.count("\n") == 1 and "summarize the baseline dataset again" in err


def test_a_comparison_of_two_configs_says_so():
    base = load_summary(str(GOLDEN))
    other = {**base, "dataset": {**base["dataset"], "dataset_hash": "0" * 16}}
    assert "of different configs" in generators_line(base, other)
    assert "different configs" not in generators_line(base, base)
