"""Is the package laid out as STYLE.md says, and do the installed commands run?"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("folder", ["generator", "datasets", "models"])
def test_folder_refuses_its_bare_name(folder):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run([sys.executable, "-c", f"import {folder}"], cwd=ROOT, env=env,
                       capture_output=True, text=True)
    assert r.returncode != 0
    assert f"brsbench.{folder}" in r.stderr and "ImportError" in r.stderr


def test_mapped_packages_import():
    import brsbench
    import brsbench.conf
    import brsbench.datasets
    import brsbench.generator
    import brsbench.models

    assert brsbench.__version__
    assert Path(brsbench.generator.__file__).parent.name == "generator"


def _command(name):
    exe = shutil.which(name) or str(Path(sys.executable).parent / name)
    if not Path(exe).exists():
        pytest.fail(f"{name} is not installed; run pip install -e .")
    return exe


def test_simulate_command_runs():
    r = subprocess.run([_command("brsbench-simulate"), "duration_s=0.1", "settle_s=0.05",
                        "defect_mm=0.6"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "acc_y4" in r.stdout and "fb" in r.stdout


def test_simulate_command_saves_the_record(tmp_path):
    import numpy as np

    out = tmp_path / "rec.npz"
    r = subprocess.run([_command("brsbench-simulate"), "duration_s=0.05", "settle_s=0.02",
                        f"out={out}"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    data = np.load(out)
    assert data["signals"].shape == (2, 1280)
    assert list(data["channels"]) == ["acc_x4", "acc_y4"]


def test_simulate_command_refuses_bad_input_in_one_line():
    r = subprocess.run([_command("brsbench-simulate"), "defect_mm=12"], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 2
    assert "defect_mm" in r.stderr and "Traceback" not in r.stderr


def test_main_job_commands_run_end_to_end(tmp_path):
    """The README's main job (Makefile `run`) on the tiny preset: generate, bench, leaderboard."""
    data, results = tmp_path / "data", tmp_path / "results"
    r = subprocess.run([_command("brsbench-generate"), "dataset=tiny", f"out_dir={data}",
                        "progress=false"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    r = subprocess.run([_command("brsbench-bench"), "-m", f"data_dir={data}",
                        f"results_dir={results}", "model=random_forest,logreg,envelope_rule,majority",
                        "task=detect,size", "split=iid", "seed=0", f"hydra.sweep.dir={tmp_path / 'mr'}"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    r = subprocess.run([_command("brsbench-bench"), f"data_dir={data}", f"results_dir={results}",
                        "model=wdcnn", "model.estimator.epochs=1", "task=detect"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "wdcnn detect" in r.stdout.replace("  ", " ").replace("  ", " ")
    r = subprocess.run([_command("brsbench-leaderboard"), str(results)], capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "## detect / iid" in r.stdout and "| 1 |" in r.stdout and "wdcnn" in r.stdout
    assert (results / "leaderboard.csv").exists()
    r = subprocess.run([_command("brsbench-bench"), f"data_dir={data}", f"results_dir={results}",
                        "task=size", "split=size_shift"], capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 2 and "detection split" in r.stderr
