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


def test_killed_run_resumes_to_the_same_dataset(tiny_dir, tmp_path):
    out = tmp_path / "killed"
    exe = str(Path(sys.executable).parent / "brsbench-generate")
    # one simulation per row group, so the first shard is mid-write for a while
    args = [exe, "dataset=tiny", f"out_dir={out}", "batch_size=1", "progress=false",
            "duration_s=0.96"]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.time() + 120
    data = out / "data"
    while time.time() < deadline:  # wait until a shard is being written, then kill -9
        if data.exists() and any(p.name.startswith(".") for p in data.iterdir()):
            break
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (out / "manifest.json").exists()
    finished = [p.name for p in data.iterdir() if not p.name.startswith(".")]
    assert "part-00001-of-00002.parquet" not in finished  # no partial shard under a real name
    ref = tmp_path / "ref"
    r = _cli(["dataset=tiny", f"out_dir={ref}", "progress=false", "duration_s=0.96"])
    assert r.returncode == 0, r.stderr
    r = _cli(["dataset=tiny", f"out_dir={out}", "progress=false", "duration_s=0.96"])
    assert r.returncode == 0, r.stderr
    assert not [p for p in data.iterdir() if p.name.startswith(".")]  # stale temporaries gone
    assert _shard_bytes(out) == _shard_bytes(ref)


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
    ds = open_dataset(str(out))  # size and footer are intact...
    with pytest.raises(CorruptShardError, match="part-00001-of-00002"):
        read_table(ds)  # ...but the page checksums are not
    with pytest.raises(CorruptShardError, match="part-00001-of-00002"):
        list(ShardedWindows(str(out)))


def test_missing_manifest_says_how_to_finish(tmp_path):
    tiny(tmp_path / "ds", shard={"count": 2, "index": 0})
    with pytest.raises(FileNotFoundError, match="rerun brsbench-generate"):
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


def test_bad_input_on_the_command_line_is_one_line(tmp_path):
    r = _cli(["dataset=tiny", f"out_dir={tmp_path / 'x'}", "sweep.speed_rpm=[4000,-1]"])
    assert r.returncode == 2
    assert "sweep.speed_rpm[1]" in r.stderr and "Traceback" not in r.stderr
    r = _cli(["dataset=nope", f"out_dir={tmp_path / 'x'}"])
    assert r.returncode != 0 and "tiny" in r.stderr  # Hydra lists the presets


def test_a_failed_write_leaves_no_shard(tmp_path, monkeypatch):
    import brsbench.datasets.write as W

    real = W._Rows.table
    calls = {"n": 0}

    def failing(self):
        calls["n"] += 1
        if calls["n"] == 2:
            raise OSError("disk full")
        return real(self)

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
