"""Does every command take the one error path: a user error or a failed simulation is one line
naming the key or the case with exit 2, a bad config too, and only a bug prints a traceback?"""

import pytest

from brsbench.cli import guarded, hydra_command
from brsbench.cli.bench import main as bench_main
from brsbench.cli.bifurcation import main as bifurcation_main
from brsbench.cli.generate import main as generate_main
from brsbench.cli.importing import main as import_main
from brsbench.cli.leaderboard import main as leaderboard_main
from brsbench.cli.predict import main as predict_main
from brsbench.cli.simulate import main as simulate_main
from brsbench.cli.stats import main as stats_main

SHORT = ["duration_s=0.02", "settle_s=0.01"]


def _exit(capsys, main, argv):
    with pytest.raises(SystemExit) as info:
        main(argv)
    err = capsys.readouterr().err
    return info.value.code, err


def _one_line(err):
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize("main, argv, words", [
    (simulate_main, ["defect_mm=12", *SHORT], ["defect_mm", "12", "ball diameter"]),
    (simulate_main, ["speed_rpm=70000", *SHORT], ["speed_rpm", "70000", "50000"]),
    (simulate_main, ["rotor.e_um=9000", "speed_rpm=40000", "seed=9", *SHORT],
     ["seed=9", "speed_rpm=40000", "left its bearings"]),
    (simulate_main, ["integrator.max_steps=50", "seed=4", *SHORT], ["seed=4", "max_steps"]),
    (bifurcation_main, ["out_dir=unused", "speeds.n=1", "speeds.start_rpm=30000",
                        "speeds.stop_rpm=30000", "revolutions=16", "integrator.max_steps=50",
                        "progress=false"],
     ["30000 rpm", "max_steps"]),
    (generate_main, ["dataset=tiny", "out_dir=unused", "sweep.defect_mm=[0,9]"],
     ["sweep.defect_mm[1]", "ball"]),
    (bench_main, ["data_dir=/nonexistent/ds"], ["/nonexistent/ds", "no such folder"]),
    (bench_main, ["data_dir=/nonexistent/ds", "+split.history_recording=[3]"],
     ["split.history_recording", "is not a key of split=iid", "fractions"]),
    (bench_main, ["data_dir=/nonexistent/ds", "split=sim2real", "split.test_dir=x",
                  "+split.history_recording=[3]"],
     ["split.history_recording", "is not a key of split=sim2real", "history_recordings"]),
    (bench_main, ["data_dir=/nonexistent/ds", "+split.low_snr_db=3"],
     ["split.low_snr_db", "is not a key of split=iid"]),
    (predict_main, ["model=/nonexistent/m.json", "data_dir=/nonexistent/ds",
                    "+history_recording=[3]"],
     ["history_recording is not a key of PredictConfig", "history_recordings"]),
    (predict_main, ["data_dir=/nonexistent/ds"], ["model must be", "pass model=<path>"]),
    (leaderboard_main, ["/nonexistent/results"], ["/nonexistent/results"]),
    (stats_main, ["summarize", "/nonexistent/ds"], ["/nonexistent/ds"]),
    (import_main, ["src_dir=/nonexistent/cwru", "out_dir=unused", "recordings=[118]"],
     ["/nonexistent/cwru/118.mat", "no such file"]),
    (import_main, ["source=files", "src_dir=.", "out_dir=unused"], ["table", "CSV"]),
])
def test_user_errors_are_one_line_with_exit_2(capsys, main, argv, words):
    code, err = _exit(capsys, main, argv)
    assert code == 2
    line = _one_line(err)
    for w in words:
        assert w in line, line


@pytest.mark.parametrize("main, argv, words", [
    (simulate_main, ["speed_rpm=fast"], ["speed_rpm=fast", "a value of the key's type"]),
    (simulate_main, ["rotor.cn=5"], ["rotor.cn", "check the key's spelling"]),
    (simulate_main, ["colour=red"], ["colour", "--cfg job"]),
    (generate_main, ["dataset=tiny", "out_dir=unused", "sweep.speed=[4000]"],
     ["sweep.speed", "not in 'SweepConfig'", "spelling"]),
    (generate_main, ["dataset=tinyy", "out_dir=unused"],
     ["dataset/tinyy", "Available options in 'dataset': benchmark, cwru", "choose one"]),
])
def test_a_config_hydra_cannot_compose_is_one_line_with_exit_2(capsys, main, argv, words):
    """Hydra's own several lines (and its '+key' hint, which would add a misspelt key rather
    than fix it) said again as the project's one line, with the fix."""
    code, err = _exit(capsys, main, argv)
    assert code == 2
    line = _one_line(err)
    assert "To append" not in line and "HYDRA_FULL_ERROR" not in line
    for w in words:
        assert w in line, line


def test_a_bug_keeps_its_traceback(capsys):
    def task(cfg):
        raise KeyError("a bug")

    main = hydra_command("simulate", task)
    code, err = _exit(capsys, main, SHORT)
    assert code == 1 and "Traceback" in err and "KeyError" in err
    with pytest.raises(ZeroDivisionError):  # outside Hydra, a bug is not swallowed either
        guarded(lambda: 1 / 0)


def test_a_task_the_dataset_cannot_pose_is_one_line_naming_the_fix(capsys, tiny_dir,
                                                                  tmp_path):
    from brsbench.cli.score import main as score_main

    # tiny sweeps the ball alone: no race defect for diagnose to tell from a ball defect
    code, err = _exit(capsys, bench_main, [f"data_dir={tiny_dir}", "task=diagnose",
                                           f"results_dir={tmp_path}"])
    line = _one_line(err)
    assert code == 2
    for w in ("task=diagnose", "no race defect", "sweep.defect_location=[ball,inner,outer]"):
        assert w in line, line
    code, err = _exit(capsys, score_main, ["keys", tiny_dir, "--task", "diagnose",
                                           "--out", str(tmp_path / "k.csv")])
    assert code == 2 and "task=diagnose" in _one_line(err)
    code, err = _exit(capsys, bench_main, [f"data_dir={tiny_dir}", "task.name=sort",
                                           f"results_dir={tmp_path}"])
    line = _one_line(err)
    assert code == 2 and "'sort'" in line and "diagnose" in line and "conf/task/" in line


def test_a_test_set_of_one_class_is_said_so(tmp_path, capsys):
    """A real test set of healthy recordings only scores balanced accuracy 1.000 by calling
    every window healthy: the record counts the classes present and the command says so."""
    from tinyset import real_recordings, rig

    synth = rig(tmp_path / "synth", duration_s=0.4, replicates=2)
    real = real_recordings(tmp_path, [("healthy", 1.0)], name="only_healthy")
    bench_main([f"data_dir={synth}", f"results_dir={tmp_path / 'r'}", "model=rms_kurtosis",
                "split=sim2real", f"split.test_dir={real}", "split.validation=random",
                "normalize=recording"])
    out = capsys.readouterr().out
    assert "note: the test windows hold 1 of the 2 classes ['healthy', 'defective']" in out
    import json

    rec = json.loads((tmp_path / "r/detect/sim2real/rms_kurtosis/seed0.json").read_text())
    assert rec["metrics"]["classes_present"] == 1
    # the same recording as the machine's history: the run says what the alarm set on it
    # scores and the figure the history pick reads, as its record holds them
    bench_main([f"data_dir={synth}", f"results_dir={tmp_path / 'h'}", "model=rms_kurtosis",
                "split=sim2real", f"split.test_dir={real}", "split.validation=random",
                "normalize=recording", "split.history_recordings=[0]"])
    out = capsys.readouterr().out
    h = json.loads((tmp_path / "h/detect/sim2real/rms_kurtosis/seed0.json").read_text())[
        "sim2real"]["corrected"]["history"]
    assert (f"under the history threshold: balanced accuracy {h['balanced_accuracy']:.3f}; the "
            f"history's AUROC against the machine's other 4 windows (no label read) "
            f"{h['auroc_against_target']:.3f}") in out


@pytest.mark.parametrize("exc, code, said", [
    (KeyboardInterrupt, 130, "interrupted: every file is written whole or not at all"),
    (BrokenPipeError, 141, ""),
])
def test_an_interrupt_or_a_closed_pipe_is_no_traceback(capsys, exc, code, said):
    def task(cfg):
        raise exc

    main = hydra_command("simulate", task)
    with pytest.raises(SystemExit) as info:
        main(["duration_s=0.01"])
    err = capsys.readouterr().err
    assert info.value.code == code and "Traceback" not in err and said in err
