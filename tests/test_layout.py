"""Is the package laid out as the README's "Layout" section says (floors that import only downwards,
no circles), and do the installed commands run?"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("folder", ["generator", "datasets", "models", "cli"])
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


COMMANDS = ["brsbench-simulate", "brsbench-generate", "brsbench-bench", "brsbench-leaderboard",
            "brsbench-bifurcation", "brsbench-stats", "brsbench-paper", "brsbench-import",
            "brsbench-predict", "brsbench-score"]


def test_every_command_is_installed_and_resolves():
    from importlib.metadata import entry_points

    eps = {ep.name: ep for ep in entry_points(group="console_scripts")
           if ep.name.startswith("brsbench-")}
    assert sorted(eps) == sorted(COMMANDS)
    for name, ep in eps.items():
        assert callable(ep.load()), name
        _command(name)


def test_an_installed_command_runs_as_a_user_runs_it():
    # one interpreter start for the real entry point; what each command does is tested
    # in-process (here and in the packages' tests), without paying a start each
    r = subprocess.run([_command("brsbench-simulate"), "duration_s=0.05", "settle_s=0.02",
                        "defect_mm=0.6"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "acc_y4" in r.stdout and "fb" in r.stdout


def test_simulate_command_runs_and_saves_the_record(tmp_path, capsys):
    import numpy as np

    from brsbench.cli.simulate import main

    out = tmp_path / "rec.npz"
    main(["duration_s=0.05", "settle_s=0.02", "defect_mm=0.6", f"out={out}"])
    text = capsys.readouterr().out
    assert "acc_y4" in text and "fb" in text and f"wrote {out}" in text
    data = np.load(out)
    assert data["signals"].shape == (2, 1280)
    assert list(data["channels"]) == ["acc_x4", "acc_y4"]


def test_main_job_commands_run_end_to_end(tiny_dir, tmp_path, capsys):
    """The README's main job (Makefile `run`) on the tiny preset: bench, leaderboard."""
    from brsbench.cli.bench import main as bench
    from brsbench.cli.leaderboard import main as leaderboard

    results = tmp_path / "results"
    bench(["-m", f"data_dir={tiny_dir}", f"results_dir={results}",
           "model=random_forest,logreg,envelope_rule,majority", "task=detect,size", "split=iid",
           "seed=0", f"hydra.sweep.dir={tmp_path / 'mr'}"])
    bench([f"data_dir={tiny_dir}", f"results_dir={results}", "model=wdcnn",
           "model.estimator.epochs=1", "task=detect"])
    out = capsys.readouterr().out
    assert " ".join(out.split()).count("seed 0: accuracy") == 9
    assert "wdcnn detect iid seed 0" in " ".join(out.split())
    assert (results / "detect" / "iid" / "wdcnn" / "seed0.pt").exists()
    leaderboard([str(results)])
    out = capsys.readouterr().out
    assert "## detect / iid" in out and "| 1 |" in out and "wdcnn" in out
    assert (results / "leaderboard.csv").exists()
    with pytest.raises(SystemExit) as info:
        bench([f"data_dir={tiny_dir}", f"results_dir={results}", "task=size",
               "split=size_shift"])
    assert info.value.code == 2 and "detection split" in capsys.readouterr().err


LAYERS = {"config": 0, "errors": 0, "files": 0, "generator": 1, "analysis": 2, "datasets": 3,
          "models": 4, "cli": 5}
FOLDERS = {"generator": "generator", "analysis": "analysis", "datasets": "datasets",
           "models": "models", "cli": "cli"}


def _layer_of_module(dotted: str) -> int | None:
    parts = dotted.split(".")
    if parts[0] != "brsbench" or len(parts) == 1:
        return None
    return LAYERS.get(parts[1])


def test_each_layer_imports_only_the_layers_below_it():
    import ast

    files = [(ROOT / "brsbench" / f"{m}.py", 0) for m in ("config", "errors", "files")]
    for folder, layer in FOLDERS.items():
        files += [(p, LAYERS[layer]) for p in (ROOT / folder).glob("*.py")]
    assert len(files) > 30
    wrong = []
    for path, own in files:
        where = path.relative_to(ROOT)
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module] if node.module and node.level == 0 else []
                # a private name stays in its file; the one exception is a package's own
                # kernel module, which its drivers wrap (STYLE: thin Python wrappers)
                wrong += [f"{where} imports the private {a.name} from {node.module or '.'}"
                          for a in node.names if a.name.startswith("_")
                          and not (a.name == "_kernels" and node.level == 1)]
            else:
                continue
            for name in names:
                layer = _layer_of_module(name)
                if layer is not None and layer > own:
                    wrong.append(f"{where} imports {name}, a layer above it")
                if name.startswith("brsbench.") and any(p.startswith("_")
                                                        for p in name.split(".")[1:]):
                    wrong.append(f"{where} imports the private module {name}")
    assert wrong == []



def _project_modules() -> dict[str, Path]:
    """Every module of the package by its dotted name (``brsbench.datasets.importer``)."""
    mods = {f"brsbench.{m}": ROOT / "brsbench" / f"{m}.py" for m in ("config", "errors", "files")}
    for folder, pkg in FOLDERS.items():
        for p in (ROOT / folder).glob("*.py"):
            name = f"brsbench.{pkg}" + ("" if p.stem == "__init__" else f".{p.stem}")
            mods[name] = p
    return mods


def _imports_of(name: str, path: Path, modules: dict) -> set[str]:
    """The project modules ``name`` imports anywhere in its file, at its top or inside a
    function (where an import hides a circle from the interpreter, not from a reader):
    absolute and relative, ``from . import x`` resolved to the module ``x``."""
    import ast

    package = name if path.stem == "__init__" else name.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[:len(package.split(".")) - (node.level - 1)]
                base = ".".join(up + ([node.module] if node.module else []))
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base
                       for a in node.names]
        else:
            continue
        for t in targets:
            while t and t not in modules:  # brsbench.generator.geometry.x -> the module
                t = t.rpartition(".")[0]
            if t and t != name and not modules.get(t, Path()).stem == "__init__":
                out.add(t)
    return out


def test_no_import_circle_even_through_function_level_imports():
    modules = _project_modules()
    graph = {m: _imports_of(m, p, modules) for m, p in modules.items()}
    assert graph["brsbench.datasets.importer"], "the import graph found nothing"
    circles, state = [], {}

    def visit(m, stack):
        state[m] = 1
        for n in sorted(graph.get(m, ())):
            if state.get(n) == 1:
                circles.append(" -> ".join(stack[stack.index(n):] + [n]))
            elif n not in state:
                visit(n, stack + [n])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert circles == []
