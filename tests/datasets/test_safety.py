"""Same config, same bytes; shard counts and launchers give the same rows; interrupted runs
resume to the same dataset; foreign and corrupted data are refused by name."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow as pa
import pytest

from brsbench.datasets import (
    CorruptShardError,
    DatasetExistsError,
    open_dataset,
    read_table,
)
from brsbench.datasets.torch import ShardedWindows

from tinyset import tiny

KEY = ["sim_id", "snr_db", "window_index"]


def _rows(path) -> pa.Table:
    t = read_table(open_dataset(str(path)))
    return t.sort_by([(k, "ascending") for k in KEY])


def _shard_bytes(path):
    return {p.name: p.read_bytes() for p in sorted((Path(path) / "data").iterdir())}


def test_same_config_same_bytes(tiny_dir, tmp_path):
    tiny(tmp_path / "again")
    assert _shard_bytes(tmp_path / "again") == _shard_bytes(tiny_dir)


@pytest.mark.parametrize("count", [1, 4])
def test_shard_count_does_not_change_the_rows(tiny_dir, tmp_path, count):
    tiny(tmp_path / "ds", shard={"count": count})
    assert len(list((tmp_path / "ds" / "data").iterdir())) == count
    assert _rows(tmp_path / "ds").equals(_rows(tiny_dir))


def test_single_shard_jobs_finish_the_dataset(tiny_dir, tmp_path):
    out = tmp_path / "jobs"
    r1 = tiny(out, shard={"count": 2, "index": 1})
    assert r1.written == [1] and not r1.complete and not (out / "manifest.json").exists()
    r0 = tiny(out, shard={"count": 2, "index": 0})
    assert r0.written == [0] and r0.complete
    assert _shard_bytes(out) == _shard_bytes(tiny_dir)


def test_rerun_skips_verified_shards_and_rewrites_bad_ones(tmp_path):
    out = tmp_path / "ds"
    tiny(out)
    again = tiny(out)
    assert again.written == [] and again.skipped == [0, 1] and again.complete
    shard = out / "data" / "part-00001-of-00002.parquet"
    good = shard.read_bytes()
    shard.write_bytes(good[:-100])  # truncated: the checksum fails, so it is rewritten
    fixed = tiny(out)
    assert fixed.written == [1] and fixed.skipped == [0]
    assert shard.read_bytes() == good


def _cli(args, **kw):
    exe = str(Path(sys.executable).parent / "brsbench-generate")
    return subprocess.run([exe, *args], capture_output=True, text=True, timeout=600, **kw)


#: A child process that writes `tiny` at 0.96 s, one simulation per row group, and freezes
#: (after writing a marker file) on its sixth row group: shard 0 (four) is finished, shard 1 is
#: half-written in its temporary file, and the parent kills it there, deterministically.
_FREEZE = """
import sys, time
import brsbench.datasets.write as W
real, calls = W._Rows.table, []
def table(self, schema):
    calls.append(1)
    if len(calls) == 6:
        open(sys.argv[2], "w").close()
        time.sleep(600)
    return real(self, schema)
W._Rows.table = table
from tinyset import tiny
tiny(sys.argv[1], batch_size=1, duration_s=0.96, shard={"count": 2})
"""


def test_killed_run_resumes_to_the_same_dataset(tmp_path):
    out, marker = tmp_path / "killed", tmp_path / "frozen"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[1])}
    proc = subprocess.Popen([sys.executable, "-c", _FREEZE, str(out), str(marker)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.time() + 300
    while not marker.exists():
        assert proc.poll() is None, proc.stderr.read().decode()
        assert time.time() < deadline, "the child never reached its sixth row group"
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    data = out / "data"
    assert not (out / "manifest.json").exists()
    finished = sorted(p.name for p in data.iterdir() if not p.name.startswith("."))
    assert finished == ["part-00000-of-00002.parquet"]  # no partial shard under a real name
    assert [p for p in data.iterdir() if p.name.startswith(".")]  # shard 1 was mid-write
    same = dict(batch_size=1, duration_s=0.96, shard={"count": 2})  # row groups as the child's
    ref = tiny(tmp_path / "ref", **same)
    r = tiny(out, **same)
    assert r.skipped == [0] and r.written == [1] and r.complete and ref.complete
    assert not [p for p in data.iterdir() if p.name.startswith(".")]  # stale temporaries gone
    assert _shard_bytes(out) == _shard_bytes(tmp_path / "ref")


def test_a_sweep_of_ints_and_one_of_floats_are_one_dataset(tmp_path):
    out = tmp_path / "ds"
    sweep = {"speed_rpm": [4000, 6000], "defect_mm": [0, 0.15, 0.3, 0.6], "clearance_um": [1],
             "snr_db": [float("inf"), 0]}
    first = tiny(out, sweep=sweep)
    assert first.complete and sorted(first.written) == [0, 1]
    floats = {k: [float(v) for v in vals] for k, vals in sweep.items()}
    again = tiny(out, sweep=floats, seed="0")  # and a seed given as a string
    assert again.dataset_hash == first.dataset_hash
    assert again.written == [] and sorted(again.skipped) == [0, 1] and again.complete


def test_bad_values_are_refused_before_anything_is_written(tmp_path):
    cases = [({"rotor": {"masses_kg": [1.5, 2.0, 4.0, 1.5, 5000.0]}}, r"rotor.masses_kg\[4\]"),
             ({"sweep": {"snr_db": [float("-inf")]}}, r"sweep.snr_db\[0\]"),
             ({"sweep": {"clearance_um": [float("nan")]}}, r"sweep.clearance_um\[0\]"),
             ({"sweep": {"speed_rpm": [60000.0]}}, r"sweep.speed_rpm\[0\].*50000"),
             ({"window": "wide"}, r"window must be an integer, got 'wide'"),
             ({"rotor": {"k34": "stiff"}}, r"rotor.k34 must be a number"),
             ({"noise": {"slip_pct": 25.0}}, r"noise.slip_pct")]
    for overrides, match in cases:
        with pytest.raises(ValueError, match=match):
            tiny(tmp_path / "ds", **overrides)
        assert not (tmp_path / "ds").exists()


def test_a_non_finite_window_is_never_written(tmp_path, monkeypatch):
    import numpy as np

    import brsbench.datasets.write as W
    from brsbench.errors import SimulationError

    real = W.simulate_batch

    def poisoned(cases, **kw):
        sims = real(cases, **kw)
        sims[1].signals[0, 100] = np.nan
        return sims

    monkeypatch.setattr(W, "simulate_batch", poisoned)
    with pytest.raises(SimulationError, match=r"simulation \d+ \(seed=\d+.*non-finite.*acc_x4"):
        tiny(tmp_path / "ds", shard={"count": 1})
    assert [p for p in (tmp_path / "ds" / "data").iterdir()] == []
    assert not (tmp_path / "ds" / "_shards").exists()


def test_a_failed_statistics_pass_leaves_the_dataset_resumable(tiny_dir, tmp_path,
                                                               monkeypatch):
    import brsbench.datasets.write as W
    from brsbench.datasets.read import read_manifest

    def failing(*a, **k):
        raise MemoryError("statistics pass")

    monkeypatch.setattr(W, "summarize_shards", failing)
    out = tmp_path / "ds"
    with pytest.raises(MemoryError):
        tiny(out)
    assert not (out / "manifest.json").exists()  # not marked complete
    with pytest.raises(FileNotFoundError, match="not a finished brsbench dataset"):
        read_manifest(str(out))
    monkeypatch.undo()
    r = tiny(out)
    assert r.written == [] and sorted(r.skipped) == [0, 1] and r.complete
    assert _shard_bytes(out) == _shard_bytes(tiny_dir)
    assert (out / "stats.json").read_bytes() == (Path(tiny_dir) / "stats.json").read_bytes()


#: A job writing shard 0 of tiny that waits, before it moves its shard into place, until the
#: file named by argv[3] exists; then writes argv[2] when done. Two of them race on one shard.
_RACER = """
import os, sys, time
import brsbench.datasets.write as W
real = W.ShardFile.commit
def commit(self, skip_verified=False):
    while not os.path.exists(sys.argv[3]):
        time.sleep(0.01)
    ok = real(self, skip_verified)
    open(sys.argv[2], "w").write("written" if ok else "skipped")
    return ok
W.ShardFile.commit = commit
from tinyset import tiny
r = tiny(sys.argv[1], shard={"count": 2, "index": 0})
print(r.written, r.skipped)
"""


def test_two_jobs_writing_one_shard_both_end_cleanly(tiny_dir, tmp_path):
    out = tmp_path / "ds"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[1])}
    go, a_done, b_done = tmp_path / "go", tmp_path / "a", tmp_path / "b"
    # job A moves as soon as both have written their copy; job B only after A has finished
    a = subprocess.Popen([sys.executable, "-c", _RACER, str(out), str(a_done), str(go)],
                         env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    b = subprocess.Popen([sys.executable, "-c", _RACER, str(out), str(b_done), str(a_done)],
                         env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    def copies():
        return len(list((out / "data").glob(".part-00000*"))) if (out / "data").exists() else 0

    deadline = time.time() + 300
    while copies() < 2:
        assert a.poll() is None and b.poll() is None, (a.stderr.read(), b.stderr.read())
        assert time.time() < deadline, "the two jobs never both held a temporary copy"
        time.sleep(0.01)
    go.touch()
    (a_out, a_err), (b_out, b_err) = a.communicate(timeout=300), b.communicate(timeout=300)
    assert a.returncode == 0 and b.returncode == 0, (a_err, b_err)
    assert "Traceback" not in a_err + b_err
    assert a_done.read_text() == "written" and b_done.read_text() == "skipped"
    assert a_out.split() == ["[0]", "[]"] and b_out.split() == ["[]", "[0]"]
    assert not [p for p in (out / "data").iterdir() if p.name.startswith(".")]
    ref = Path(tiny_dir) / "data" / "part-00000-of-00002.parquet"
    assert (out / "data" / "part-00000-of-00002.parquet").read_bytes() == ref.read_bytes()


def test_interrupted_in_process_leaves_nothing_partial(tmp_path, monkeypatch):
    import brsbench.datasets.write as W

    real = W.simulate_batch
    calls = {"n": 0}

    def interrupted(*a, **k):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return real(*a, **k)

    monkeypatch.setattr(W, "simulate_batch", interrupted)
    with pytest.raises(KeyboardInterrupt):
        tiny(tmp_path / "ds", batch_size=2, shard={"count": 1})
    assert list((tmp_path / "ds" / "data").iterdir()) == []


def test_another_config_is_refused_unless_overwrite(tiny_dir, tmp_path):
    out = tmp_path / "ds"
    shutil.copytree(tiny_dir, out)
    with pytest.raises(DatasetExistsError, match="another config"):
        tiny(out, seed=1)
    with pytest.raises(DatasetExistsError, match="another config"):
        tiny(out, shard={"count": 4})
    r = tiny(out, seed=1, shard={"count": 4}, overwrite=True)
    assert r.complete and len(list((out / "data").iterdir())) == 4
    assert len(list((out / "_shards").iterdir())) == 4
    assert json.loads((out / "manifest.json").read_text())["n_shards"] == 4


def test_overwrite_never_replaces_a_readme_of_someone_else(tiny_dir, tmp_path):
    """overwrite=true replaces the dataset's own files only: a user's README.md where the card
    would go is refused and kept; the dataset's own card is replaced as before."""
    out = tmp_path / "ds"
    out.mkdir()
    (out / "README.md").write_text("my notes on this machine\n")
    with pytest.raises(DatasetExistsError, match="README.md that is not a brsbench dataset card"):
        tiny(out, overwrite=True)
    assert (out / "README.md").read_text() == "my notes on this machine\n"
    assert not (out / "manifest.json").exists()
    (out / "README.md").unlink()
    assert tiny(out, overwrite=True).complete
    assert tiny(out, seed=1, overwrite=True).complete  # its own card: replaced
    assert "dataset_hash" in (out / "README.md").read_text()


def test_truncated_shard_is_named(tiny_dir, tmp_path):
    out = tmp_path / "ds"
    shutil.copytree(tiny_dir, out)
    shard = out / "data" / "part-00000-of-00002.parquet"
    shard.write_bytes(shard.read_bytes()[:5000])
    with pytest.raises(CorruptShardError, match="part-00000-of-00002"):
        open_dataset(str(out))


def test_corrupted_shard_is_named_on_read(tiny_dir, tmp_path):
    out = tmp_path / "ds"
    shutil.copytree(tiny_dir, out)
    shard = out / "data" / "part-00001-of-00002.parquet"
    data = bytearray(shard.read_bytes())
    for i in range(2000, 2100):  # inside the first signal page, same size
        data[i] ^= 0xFF
    shard.write_bytes(bytes(data))
    with pytest.raises(CorruptShardError, match="part-00001-of-00002"):
        open_dataset(str(out), checksum=True)
    ds = open_dataset(str(out), checksum=False)  # size and footer are intact...
    with pytest.raises(CorruptShardError, match="part-00001-of-00002"):
        read_table(ds)  # ...but the page checksums are not
    with pytest.raises(CorruptShardError, match="part-00001-of-00002"):
        list(ShardedWindows(str(out)))


def test_missing_manifest_says_how_to_finish(tmp_path):
    tiny(tmp_path / "ds", shard={"count": 2, "index": 0})
    with pytest.raises(FileNotFoundError, match="rerun the command.*brsbench-generate"):
        open_dataset(str(tmp_path / "ds"))


def test_uri_output(tiny_dir, tmp_path):
    uri = (tmp_path / "viauri").as_uri()
    assert uri.startswith("file://")
    tiny(uri)
    assert _rows(uri).equals(_rows(tiny_dir))
    with pytest.raises(ValueError, match="out_dir"):
        tiny("nosuchscheme://bucket/x")


def test_command_line_and_joblib_launcher_give_the_same_rows(tiny_dir, tmp_path):
    out = tmp_path / "joblib"
    r = _cli(["-m", "dataset=tiny", f"out_dir={out}", "shard.index=0,1",
              "hydra/launcher=joblib", "hydra.launcher.n_jobs=2", "n_threads=1",
              "progress=false", f"hydra.sweep.dir={tmp_path / 'mr'}"], cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert _shard_bytes(out) == _shard_bytes(tiny_dir)
    man = json.loads((out / "manifest.json").read_text())
    assert man["command"].startswith("brsbench-generate -m dataset=tiny")
    assert "shard.index=range(0,2)" in man["command"]


def test_submitit_local_executor_gives_the_same_rows(tiny_dir, tmp_path):
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher")
    out = tmp_path / "submitit"
    r = _cli(["-m", "dataset=tiny", f"out_dir={out}", "shard.index=0,1",
              "hydra/launcher=submitit_local", "hydra.launcher.timeout_min=10",
              "n_threads=1", "progress=false", f"hydra.sweep.dir={tmp_path / 'mr'}"],
             cwd=tmp_path, env={**os.environ, "PYTHONUNBUFFERED": "1"})
    assert r.returncode == 0, r.stderr
    assert _shard_bytes(out) == _shard_bytes(tiny_dir)


def test_bad_input_on_the_command_line_is_one_line(tmp_path, capsys):
    from brsbench.cli.generate import main

    for argv, words in ((["sweep.speed_rpm=[4000,-1]"], ["sweep.speed_rpm[1]", "-1"]),
                        (["dataset=nope"], ["tiny"])):  # Hydra lists the presets
        with pytest.raises(SystemExit) as info:
            main(["dataset=tiny", f"out_dir={tmp_path / 'x'}", *argv])
        err = capsys.readouterr().err
        assert info.value.code == 2 and "Traceback" not in err
        assert all(w in err for w in words), err
    assert not (tmp_path / "x").exists()


def test_a_failed_write_leaves_no_shard(tmp_path, monkeypatch):
    import brsbench.datasets.write as W

    real = W._Rows.table
    calls = {"n": 0}

    def failing(self, schema):
        calls["n"] += 1
        if calls["n"] == 2:
            raise OSError("disk full")
        return real(self, schema)

    monkeypatch.setattr(W._Rows, "table", failing)
    with pytest.raises(OSError, match="disk full"):
        tiny(tmp_path / "ds", batch_size=1, shard={"count": 1})
    assert list((tmp_path / "ds" / "data").iterdir()) == []
    assert not (tmp_path / "ds" / "_shards").exists() or \
        list((tmp_path / "ds" / "_shards").iterdir()) == []


def test_ray_launcher_gives_the_same_rows(tiny_dir, tmp_path):
    pytest.importorskip("hydra_plugins.hydra_ray_launcher")
    out = tmp_path / "ray"
    r = _cli(["-m", "dataset=tiny", f"out_dir={out}", "shard.index=0,1", "hydra/launcher=ray",
              "+hydra.launcher.ray.init.num_cpus=2", "n_threads=1", "progress=false",
              f"hydra.sweep.dir={tmp_path / 'mr'}"], cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert _shard_bytes(out) == _shard_bytes(tiny_dir)


def test_a_shard_of_another_dataset_is_refused_without_the_checksums(tiny_dir, tmp_path):
    """checksum=False skips the sha256s only: a shard copied in from another dataset (of the
    manifest's size and rows) is refused by its footer's dataset hash, which is cheap."""
    out, other = tmp_path / "ds", tmp_path / "other"
    shutil.copytree(tiny_dir, out)
    tiny(other, seed=1)
    name = "data/part-00001-of-00002.parquet"
    shutil.copy(other / name, out / name)
    man = json.loads((out / "manifest.json").read_text())
    for sh in man["shards"]:  # the sizes made to agree: only the footer can tell
        if sh["file"] == name:
            sh["bytes"] = (out / name).stat().st_size
    (out / "manifest.json").write_text(json.dumps(man))
    with pytest.raises(CorruptShardError, match=r"part-00001-of-00002.*of another dataset"):
        open_dataset(str(out), checksum=False)
    with pytest.raises(CorruptShardError, match=r"part-00001-of-00002"):
        open_dataset(str(out))


def test_an_out_dir_that_cannot_be_made_is_named_by_its_key(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    with pytest.raises(OSError, match=r"out_dir='.*a_file/sub'.*pass an out_dir you can write"):
        tiny(blocker / "sub")
    assert blocker.read_text() == "x"


def test_the_out_dir_probe_leaves_a_folder_another_job_has_begun_writing_in(tmp_path,
                                                                            monkeypatch):
    """Shard jobs of one dataset start together: the folder one job made and takes back may
    already hold another's files, and is then left as it is, not an error."""
    import brsbench.datasets.writer as WR

    real_mkdir = os.mkdir
    out = tmp_path / "new" / "ds"

    def mkdir_then_another_job_writes(path, *a, **k):
        real_mkdir(path, *a, **k)
        if str(path) == str(out):
            (out / "other_job.tmp").write_text("x")

    monkeypatch.setattr(os, "mkdir", mkdir_then_another_job_writes)
    WR.check_target(WR.S.locate(str(out)), "0" * 16, overwrite=False)
    assert (out / "other_job.tmp").exists()
