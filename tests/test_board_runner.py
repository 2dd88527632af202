"""scripts/run_benchmark_board.py: the benchmark board as one longest-first queue on N workers,
run for run what brsbench-bench runs."""

import importlib.util
import json
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pandas as pd
import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "run_benchmark_board.py"


@pytest.fixture(scope="module")
def board():
    spec = importlib.util.spec_from_file_location("run_benchmark_board", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # its dataclass looks its module up
    try:
        spec.loader.exec_module(mod)
        yield mod
    finally:
        sys.modules.pop(spec.name, None)


def test_the_board_is_the_two_stream_script_s_145_runs(board):
    jobs = board.board_jobs()
    assert len(jobs) == 145 and len({j.key for j in jobs}) == 145
    per_model = Counter(j.model for j in jobs)
    # 9 (task, split) cells each; seeds 1-2 on iid (2 tasks x 2 seeds) for the seeded ones
    assert per_model["wdcnn_logenv"] == per_model["svm"] == per_model["gboost"] == 13
    assert per_model["random_forest"] == 13 and per_model["random_forest_nofreq"] == 9
    assert per_model["majority"] == per_model["knn"] == 9
    # the streams and sweeps the script ran them in: 7 processes in one, 2 in the other
    assert len({j.sweep for j in jobs if j.stream == "torch"}) == 7
    assert len({j.sweep for j in jobs if j.stream == "features"}) == 2
    nets = [j for j in jobs if j.model == "wdcnn"]
    assert all("max_train_windows=10000" in j.settings and "max_val_windows=3000" in j.settings
               for j in nets)
    assert all(j.settings == ("max_train_windows=20000",) for j in jobs if j.model == "svm")
    assert all(j.settings == () for j in jobs if j.model == "random_forest")
    o = jobs[0].overrides("data/benchmark", "out")
    assert o[:3] == ["data_dir=data/benchmark", "results_dir=out", "n_threads=1"]
    assert o[-4:] == ["task=detect", "split=iid", "seed=0", "model=wdcnn_logenv"]
    # SEEDS=0,1,2: every feature model at every seed everywhere, no separate iid sweep
    every = board.board_jobs((0, 1, 2))
    assert len({j.key for j in every}) == len(every) == 52 + 27 + 72 * 3
    assert Counter(j.model for j in every)["random_forest_nofreq"] == 27


def test_the_queue_runs_longest_first_and_beats_the_fixed_streams(board):
    J = board.Job
    jobs = [J("a", "detect", "iid", 0, stream="torch", sweep=0),
            J("b", "detect", "iid", 0, stream="torch", sweep=1),
            J("c", "detect", "iid", 0, stream="features", sweep=2),
            J("d", "detect", "iid", 0, stream="features", sweep=2),
            J("e", "detect", "iid", 0, stream="features", sweep=2)]
    cost = {j.key: s for j, s in zip(jobs, [10.0, 20.0, 30.0, 40.0, 50.0])}
    order = board.longest_first(jobs, cost)
    assert [j.model for j in order] == ["e", "d", "c", "b", "a"]
    # e | d, then c on d's worker (40 < 50), b on e's, a on c's: 50+20 against 40+30+10
    assert board.queue_wall(order, cost, 2) == 80.0
    assert board.queue_wall(order, cost, 1) == 150.0
    assert board.streams_wall(jobs, cost) == {"features": 120.0, "torch": 30.0}
    # a reading per sweep: 2 in the torch stream, 1 in the other
    assert board.streams_wall(jobs, cost, load_s=5.0) == {"features": 125.0, "torch": 40.0}


def test_expected_seconds_read_a_runs_csv(board, tmp_path):
    J = board.Job
    jobs = [J("a", "detect", "iid", 0), J("a", "size", "iid", 0), J("z", "detect", "iid", 0)]
    assert board.expected_seconds(jobs, None) == {j.key: 1.0 for j in jobs}
    runs = pd.DataFrame({"model": ["a", "a", "b"], "task": ["detect"] * 3,
                         "split": ["iid"] * 3, "train_seconds": [10.0, 30.0, 100.0],
                         "n_test": [100] * 3, "inference_windows_per_second": [10.0] * 3})
    runs.to_csv(tmp_path / "runs.csv", index=False)
    got = board.expected_seconds(jobs, tmp_path / "runs.csv")
    # training plus inference, averaged per cell; a missing cell its model's mean; a model
    # the file lacks the longest of all
    assert got == {jobs[0].key: 30.0, jobs[1].key: 30.0, jobs[2].key: 110.0}
    runs["wall_total_s"] = [5.0, 7.0, None]
    runs["wall_load_s"] = [1.0, 1.0, None]
    runs.to_csv(tmp_path / "runs.csv", index=False)
    got = board.expected_seconds(jobs, tmp_path / "runs.csv")
    assert got[jobs[0].key] == 5.0 and got[jobs[2].key] == 110.0  # wall time where recorded


def test_a_part_of_the_board_runs_as_brsbench_bench_runs_it(tiny_dir, tmp_path):
    out = tmp_path / "board"
    res = subprocess.run([sys.executable, str(SCRIPT), str(tiny_dir), str(out),
                          "--models", "majority,logreg", "--workers", "2"],
                         capture_output=True, text=True, timeout=600)
    # tiny sweeps one clearance: its clearance_shift runs fail, are named, and the rest go on
    assert res.returncode == 1, res.stderr
    assert "4 runs failed" in res.stderr and "logreg detect/clearance_shift seed 0" in res.stderr
    assert "a clearance_um shift needs at least two distinct clearance_um" in res.stderr
    assert "board: 14 of 18 runs" in res.stdout
    records = sorted(out.glob("*/*/*/seed0.json"))
    assert len(records) == 14
    # the same run from brsbench-bench gives the same record, whatever ran before it in the
    # worker
    direct = tmp_path / "direct"
    subprocess.run([str(Path(sys.executable).with_name("brsbench-bench")),
                    f"data_dir={tiny_dir}", f"results_dir={direct}", "n_threads=1",
                    "task=size", "split=iid", "seed=0", "model=logreg"],
                   check=True, capture_output=True, timeout=600)
    a = json.loads((out / "size/iid/logreg/seed0.json").read_text())
    b = json.loads((direct / "size/iid/logreg/seed0.json").read_text())
    assert a["metrics"] == b["metrics"] and a["test_rows_hash"] == b["test_rows_hash"]
    assert a["torch"] is None and set(a["timing"]) == set(b["timing"])


def test_bad_arguments_are_named(tmp_path):
    def run(*args):
        return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True,
                              text=True, timeout=120)

    r = run("--models", "wdcnn,nosuch", "--plan")
    assert r.returncode == 2 and "['nosuch'] are not on this board" in r.stderr
    r = run("--seeds", "1,2", "--plan")
    assert r.returncode == 2 and "--seeds must be" in r.stderr
    r = run("--workers", "0", "--plan")
    assert r.returncode == 2 and "--workers must be at least 1" in r.stderr
    r = run(str(tmp_path / "nothing"), str(tmp_path / "out"), "--models", "majority")
    assert r.returncode == 2 and "is not a dataset folder" in r.stderr
    r = run("--plan", "--models", "majority")
    assert r.returncode == 0 and "9 runs on 2 workers" in r.stdout
