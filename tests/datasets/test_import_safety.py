"""brsbench-import must never destroy data or write wrong data: a refused or interrupted
import leaves out_dir's dataset as it was, the hash covers every label and setting, and every
hostile file or table is refused in one line naming the file, the value and the fix."""

import dataclasses
import re
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from scipy.io import savemat

import brsbench.datasets.writer as writer
from brsbench.cli.importing import main as import_main
from brsbench.config import ImportConfig
from brsbench.datasets import load_windows, open_dataset
from brsbench.datasets.cwru import G
from brsbench.datasets.importer import import_recordings
from brsbench.errors import USER_ERRORS, DatasetExistsError

W = 256
ROOT = Path(__file__).resolve().parents[2]


def _signal(seed, n=4096):
    return np.random.default_rng(seed).standard_normal(n)


def _rows():
    return [dict(path="a.npz", variable="acc", sample_rate_hz=12000, rpm=1750, bearing="6205",
                 condition="healthy", defect_mm=0.0, recording=1),
            dict(path="b.npz", variable="acc", sample_rate_hz=12000, rpm=1750, bearing="6205",
                 condition="ball", defect_mm=0.3, recording=2)]


def _setup(tmp_path, rows=None, name="t.csv"):
    """Two recordings a.npz (healthy) and b.npz (ball) and a table of ``rows``."""
    for i, f in enumerate(("a", "b")):
        if not (tmp_path / f"{f}.npz").exists():
            np.savez(tmp_path / f"{f}.npz", acc=_signal(i), acc2=_signal(10 + i))
    pd.DataFrame(rows or _rows()).to_csv(tmp_path / name, index=False)
    return dict(source="files", src_dir=str(tmp_path), table=str(tmp_path / name),
                out_dir=str(tmp_path / "out"), window=W, progress=False)


def _snapshot(out):
    """Every file under out (hidden ones too) with its bytes."""
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(Path(out).rglob("*"))
            if p.is_file()}


def _intact(out, before):
    assert _snapshot(out) == before
    open_dataset(str(out), checksum=True)  # still opens, every shard matches its sha256


def _one_line(err):
    text = str(err)
    assert "\n" not in text, text
    return text


# ------------------------------------------------------------------ 1: nothing is lost


@pytest.mark.parametrize("bad, match", [
    (dict(recording=1000000000000), r"row 2 \(recording 1000000000000, b.npz\): recording must be an integer.*1000000000000"),
    (dict(recording=1.5), r"row 2 \(recording 1.5, b.npz\): recording must be an integer.*1.5"),
    (dict(defect_mm=9.0), r"defect_mm must be below the ball diameter of the 6205"),
    (dict(variable="nope"), r"b.npz: no variable 'nope'"),
    (dict(path="missing.npz"), r"missing.npz: no such file"),
    (dict(Scale=2.0), r"unknown column 'Scale'"),
])
@pytest.mark.parametrize("overwrite", [False, True])
def test_a_refused_import_leaves_the_dataset_in_place(tmp_path, bad, match, overwrite):
    cfg = _setup(tmp_path)
    import_recordings(**cfg)
    before = _snapshot(tmp_path / "out")
    rows = _rows()
    rows[1].update(bad)
    cfg = _setup(tmp_path, rows, name="t2.csv")
    with pytest.raises(USER_ERRORS, match=match):
        import_recordings(**cfg, overwrite=overwrite)
    _intact(tmp_path / "out", before)


@pytest.mark.parametrize("fail_at", [1, 2])
def test_an_interrupted_import_leaves_the_dataset_in_place(tmp_path, monkeypatch, fail_at):
    cfg = _setup(tmp_path)
    import_recordings(**cfg, shard_count=2)
    before = _snapshot(tmp_path / "out")
    real, calls = writer.ShardFile.write, []

    def write_table(*args, **kwargs):
        calls.append(1)
        if len(calls) == fail_at:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(writer.ShardFile, "write", write_table)
    with pytest.raises(KeyboardInterrupt):  # a replacement the user asked for, interrupted
        import_recordings(**{**cfg, "window": 128}, shard_count=2, overwrite=True)
    _intact(tmp_path / "out", before)  # no temporary left either


@pytest.mark.parametrize("stage", ["record", "move"])
def test_a_failed_commit_puts_the_previous_dataset_back(tmp_path, monkeypatch, stage):
    """A full disk or an interrupt while the first new shard goes into place (after the
    manifest was retired): the previous manifest and the record it overwrote come back."""
    cfg = _setup(tmp_path)
    import_recordings(**cfg, shard_count=2)
    before = _snapshot(tmp_path / "out")
    import brsbench.datasets.shards as S

    if stage == "record":
        real = S.write_json_atomic

        def fail(loc, path, obj):
            if "/_shards/" in path:
                raise OSError(28, "No space left on device")
            return real(loc, path, obj)

        monkeypatch.setattr(S, "write_json_atomic", fail)
    else:
        def commit(self, *a, **k):  # the record is written, the move fails
            S.write_json_atomic(self.loc, S.record_path(self.loc, self.index, self.count),
                                self.close() if self.record is None else self.record)
            raise OSError(28, "No space left on device")

        monkeypatch.setattr(writer.ShardFile, "commit", commit)
    with pytest.raises(OSError, match="No space"):
        import_recordings(**{**cfg, "window": 128}, shard_count=2, overwrite=True)
    _intact(tmp_path / "out", before)


def test_an_interrupted_first_import_leaves_no_folder(tmp_path, monkeypatch):
    cfg = _setup(tmp_path)

    def write_table(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(writer.ShardFile, "write", write_table)
    with pytest.raises(KeyboardInterrupt):
        import_recordings(**cfg)
    assert not (tmp_path / "out").exists()


def test_another_dataset_or_a_foreign_folder_is_never_replaced(tmp_path, tiny_dir):
    gen = tmp_path / "gen"
    shutil.copytree(tiny_dir, gen)
    before = _snapshot(gen)
    cfg = _setup(tmp_path)
    with pytest.raises(DatasetExistsError, match=r"another dataset \(hash .*overwrite=true"):
        import_recordings(**{**cfg, "out_dir": str(gen)})
    _intact(gen, before)
    # a folder of someone's files: its README.md is not a card to rewrite
    mine = tmp_path / "mine"
    (mine / "data").mkdir(parents=True)
    (mine / "README.md").write_text("my notes\n")
    (mine / "data" / "recording.parquet").write_bytes(b"mine")
    with pytest.raises(DatasetExistsError, match=r"files of no finished dataset of this config"):
        import_recordings(**{**cfg, "out_dir": str(mine)})
    assert (mine / "README.md").read_text() == "my notes\n"
    # not even on request: the card would take its name (nothing of the user's is lost)
    with pytest.raises(DatasetExistsError, match=r"README.md that is not a brsbench dataset"):
        import_recordings(**{**cfg, "out_dir": str(mine)}, overwrite=True)
    assert (mine / "README.md").read_text() == "my notes\n"
    # replaced on request once it is moved, and only the dataset's own files: the user's
    # file stays
    (mine / "README.md").rename(tmp_path / "my_notes.md")
    import_recordings(**{**cfg, "out_dir": str(mine)}, overwrite=True)
    assert (mine / "data" / "recording.parquet").read_bytes() == b"mine"
    open_dataset(str(mine), checksum=True)


def test_the_same_import_again_rewrites_in_place(tmp_path):
    cfg = _setup(tmp_path)
    first = import_recordings(**cfg)
    again = import_recordings(**cfg)
    assert again.dataset_hash == first.dataset_hash
    open_dataset(str(tmp_path / "out"), checksum=True)
    assert not [p for p in (tmp_path / "out").rglob(".*") if p.is_file()]


# ------------------------------------------------------------------ 2: the hash


@pytest.mark.parametrize("change", [
    dict(condition="ball", defect_mm=0.2),  # row 1 (healthy) becomes a ball defect
    dict(rpm=1797),
    dict(bearing="6203"),
    dict(scale=G),
    dict(load_hp=2),
    dict(recording=7),
    dict(variable="acc2"),
    dict(sample_rate_hz=12001),
])
def test_one_label_changes_the_hash_and_is_refused(tmp_path, change):
    cfg = _setup(tmp_path)
    if "sample_rate_hz" in change:  # a rate the resampler takes: 12001 -> 12000 is not
        change = dict(sample_rate_hz=24000)
    first = import_recordings(**cfg)
    before = _snapshot(tmp_path / "out")
    rows = _rows()
    rows[0].update(change)
    other = _setup(tmp_path, rows, name="t2.csv")
    second = import_recordings(**{**other, "out_dir": str(tmp_path / "elsewhere")})
    assert second.dataset_hash != first.dataset_hash
    with pytest.raises(DatasetExistsError, match="overwrite=true"):
        import_recordings(**other)
    _intact(tmp_path / "out", before)
    assert import_recordings(**other, overwrite=True).dataset_hash == second.dataset_hash


@pytest.mark.parametrize("setting", [dict(window=128), dict(channel="acc_y4"),
                                     dict(sample_rate_hz=6000), dict(name="other")])
def test_one_setting_changes_the_hash(tmp_path, setting):
    cfg = _setup(tmp_path)
    first = import_recordings(**cfg)
    with pytest.raises(DatasetExistsError):
        import_recordings(**{**cfg, **setting})
    second = import_recordings(**{**cfg, **setting}, overwrite=True)
    assert second.dataset_hash != first.dataset_hash


def test_a_changed_file_changes_the_hash(tmp_path):
    cfg = _setup(tmp_path)
    first = import_recordings(**cfg)
    np.savez(tmp_path / "b.npz", acc=_signal(5), acc2=_signal(11))
    with pytest.raises(DatasetExistsError):
        import_recordings(**cfg)
    assert import_recordings(**cfg, overwrite=True).dataset_hash != first.dataset_hash


def test_the_hash_does_not_depend_on_where_the_files_lie(tmp_path):
    a, b = tmp_path / "x", tmp_path / "y"
    a.mkdir()
    b.mkdir()
    assert (import_recordings(**_setup(a)).dataset_hash
            == import_recordings(**_setup(b)).dataset_hash)


# ------------------------------------------------------------------ 3: wrong data, refused


def test_a_two_column_variable_is_refused_and_single_columns_or_rows_read(tmp_path):
    x = _signal(0)
    np.savez(tmp_path / "a.npz", acc=np.stack([x, -x], axis=1))
    rows = _rows()[:1]
    with pytest.raises(ValueError, match=r"a.npz: acc has shape \(4096, 2\).*acc\[:, 0\]"):
        import_recordings(**_setup(tmp_path, rows))
    for shape in [(1, -1), (-1, 1)]:
        np.savez(tmp_path / "a.npz", acc=x.reshape(shape))
        import_recordings(**_setup(tmp_path, rows), overwrite=True)
        got, _ = load_windows(str(tmp_path / "out"))
        np.testing.assert_allclose(got[0, 0], x[:W].astype(np.float32))
    np.savez(tmp_path / "a.npz", acc=x.reshape(64, 64))
    with pytest.raises(ValueError, match=r"shape \(64, 64\)"):
        import_recordings(**_setup(tmp_path, rows))


@pytest.mark.parametrize("data, scale, match", [
    (np.full(4096, 1e39), 1.0, r"beyond float32's range"),
    (np.full(4096, 1e30), 1e9, r"beyond float32's range.*scale"),
    (np.full(4096, 1e300), 1e9, r"non-finite samples.*after scale"),
])
def test_samples_that_overflow_float32_are_refused(tmp_path, data, scale, match):
    np.savez(tmp_path / "a.npz", acc=data)
    rows = _rows()[:1]
    rows[0]["scale"] = scale
    with pytest.raises(ValueError, match="a.npz: acc has .*" + match):
        import_recordings(**_setup(tmp_path, rows))
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("row, match", [
    (dict(condition="ball", defect_mm=9.0), r"below the ball diameter of the 6205 \(7.94 mm\)"),
    (dict(condition="inner_race", defect_mm=8.0), r"below the ball diameter"),
    (dict(recording=-3), r"row 1 \(recording -3, a.npz\): recording must be an integer in \[0"),
    (dict(recording="x"), r"row 1 \(recording x, a.npz\): recording must be"),
    (dict(load_hp=1.5), r"row 1 \(recording [^)]*\): load_hp must be an integer"),
    (dict(rpm="fast"), r"row 1 \(recording [^)]*\): rpm must be a number"),
    (dict(notes="hi"), r"unknown column 'notes'"),
    (dict(Scale=2.0), r"unknown column 'Scale'; did you mean 'scale'\?"),
    (dict(sample_rate=12000), r"unknown column 'sample_rate'; did you mean 'sample_rate_hz'"),
    (dict(path=""), r"row 1 \(recording [^)]*, no path\): path is empty"),
])
def test_bad_labels_are_refused_naming_the_row(tmp_path, row, match):
    rows = _rows()[:1]
    rows[0].update(row)
    with pytest.raises(ValueError, match=match) as info:
        import_recordings(**_setup(tmp_path, rows))
    _one_line(info.value)
    assert not (tmp_path / "out").exists()


def test_one_file_on_two_rows_is_refused(tmp_path):
    rows = _rows()
    rows[1].update(path="a.npz", condition="healthy", defect_mm=0.0)  # the same, twice
    with pytest.raises(ValueError, match=r"same file .*variable 'acc': one recording listed "
                                         "twice"):
        import_recordings(**_setup(tmp_path, rows))
    rows[1].update(condition="ball", defect_mm=0.3)  # labelled healthy and ball at once
    with pytest.raises(ValueError, match=r"same file"):
        import_recordings(**_setup(tmp_path, rows))
    shutil.copy(tmp_path / "a.npz", tmp_path / "copy.npz")  # a copy under another name
    rows[1].update(path="copy.npz", variable="acc2")
    with pytest.raises(ValueError, match=r"a.npz\) and recording 2 .*copy.npz\) are the same "
                                         r"file .*labelled condition='healthy' and "
                                         r"condition='ball'"):
        import_recordings(**_setup(tmp_path, rows))
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("channel", ["sim_id", "defect_mm", "recording", "acc_yh3", "acc_y6",
                                     "acc_y4 ", "acc"])
def test_a_channel_that_is_not_a_channel_is_refused(tmp_path, channel):
    with pytest.raises(ValueError, match=r"channel = .* is not a channel.*acc_yh4"):
        import_recordings(**_setup(tmp_path), channel=channel)
    assert not (tmp_path / "out").exists()


# ------------------------------------------------------------------ 4: the command line


def _cli(capsys, argv):
    with pytest.raises(SystemExit) as info:
        import_main(argv)
    return info.value.code, capsys.readouterr().err


def test_the_documented_cwru_sensor_works_on_the_command_line(tmp_path, capsys):
    de, fe = _signal(0), _signal(1)
    savemat(tmp_path / "118.mat", {"X118_DE_time": de[:, None], "X118_FE_time": fe[:, None]})
    out = tmp_path / "out"
    import_main([f"src_dir={tmp_path}", f"out_dir={out}", "recordings=[118]",
                 "cwru_sensor=FE", "channel=acc_yh2", f"window={W}", "progress=false"])
    x, lab = load_windows(str(out))
    np.testing.assert_allclose(x[0, 0], (fe[:W] * G).astype(np.float32), rtol=1e-6)
    # the drive-end file read at the fan end: its own recording id (cwru module docstring)
    assert set(lab.column("recording").to_pylist()) == {10118}
    code, err = _cli(capsys, [f"src_dir={tmp_path}", f"out_dir={tmp_path / 'o2'}",
                              "recordings=[118]", "cwru_sensor=XX"])
    assert code == 2 and "cwru_sensor must be one of 'DE', 'FE', 'near', 'BA', got 'XX'" in err
    assert len(err.strip().splitlines()) == 1


def test_the_readme_documents_only_keys_of_the_import():
    text = (ROOT / "README.md").read_text()
    section = text[text.index("**Import.**"):text.index("**Models that travel.**")]
    keys = set(re.findall(r"`(?:brsbench-import )?([a-z_]+)=", section))
    assert "cwru_sensor" in keys and "sensor" not in keys
    assert keys <= {f.name for f in dataclasses.fields(ImportConfig)}, keys
    for path in [ROOT / "Makefile", *sorted((ROOT / "scripts").iterdir())]:
        if path.is_file() and "brsbench-import" in path.read_text(errors="replace"):
            assert not re.search(r"\bsensor=", path.read_text()), path


# ------------------------------------------------------------------ 5: hostile files


def _truncated_mat(p):
    savemat(p, {"acc": _signal(0)[:, None]})
    data = p.read_bytes()
    p.write_bytes(data[:len(data) // 2])


def _object_npz(p):
    np.savez(p, acc=np.array([1.0, "x", None], dtype=object))  # pickled inside the archive


def _npy_named_npz(p):
    with open(p, "wb") as fh:
        np.save(fh, _signal(0))


@pytest.mark.parametrize("name, make, match", [
    ("a.mat", _truncated_mat, r"a.mat: "),
    ("a.mat", lambda p: p.write_bytes(np.random.default_rng(0).bytes(4000)),
     r"a.mat: cannot be read as a MATLAB .mat file"),
    ("a.npz", _object_npz, r"a.npz: cannot be read as an .npz archive with a numeric 'acc'"),
    ("a.npz", lambda p: p.write_bytes(b"not a zip" * 100), r"a.npz: cannot be read as a numpy"),
    ("a.npz", _npy_named_npz, r"a.npz: a single .npy array"),
    ("a.csv", lambda p: p.write_text("acc\n" + "1.0\n" * 4000 + "x\n"),
     r"a.csv: column 'acc' holds string values \(such as 'x'\), not numbers"),
    ("a.parquet", lambda p: pq.write_table(pa.table({"acc": ["1"] * 4096}), p),
     r"a.parquet: column 'acc' holds string values"),
    ("a.parquet", lambda p: p.write_bytes(b"PAR1garbage"), r"a.parquet: cannot be read as a "
                                                           "PARQUET table"),
    ("a.npz", lambda p: np.savez(p, acc=np.ones(4096, dtype=complex)),
     r"a.npz: acc holds complex128 values"),
    ("a.npz", lambda p: np.savez(p, acc=np.float64(3.0)), r"a.npz: acc has shape \(\)"),
])
def test_hostile_files_are_one_line_user_errors(tmp_path, name, make, match):
    make(tmp_path / name)
    rows = _rows()[:1]
    rows[0].update(path=name)
    with pytest.raises(USER_ERRORS, match=match) as info:
        import_recordings(**_setup(tmp_path, rows))
    _one_line(info.value)
    assert not (tmp_path / "out").exists()


def test_a_truncated_mat_on_the_command_line_is_exit_2(tmp_path, capsys):
    _truncated_mat(tmp_path / "118.mat")
    code, err = _cli(capsys, [f"src_dir={tmp_path}", f"out_dir={tmp_path / 'o'}",
                              "recordings=[118]"])
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and lines[0].startswith("error: "), err
    assert f"{tmp_path}/118.mat" in lines[0] and "Traceback" not in err


@pytest.mark.parametrize("content, match", [
    (b"\xff\xfe p\x00a\x00t\x00h\x00", r"t.csv: not UTF-8 text"),
    (b"path,variable\n", r"t.csv: columns \['sample_rate_hz'"),
    (b"", r"t.csv: the table is empty"),
    (b"path,path,variable\n", r"t.csv: columns \['path'\] appear more than once"),
])
def test_bad_tables_are_refused_naming_the_table(tmp_path, content, match):
    (tmp_path / "t.csv").write_bytes(content)
    with pytest.raises(ValueError, match=match):
        import_recordings(source="files", table=str(tmp_path / "t.csv"),
                          out_dir=str(tmp_path / "out"))


def test_a_table_with_a_byte_order_mark_reads(tmp_path):
    cfg = _setup(tmp_path)
    table = Path(cfg["table"])
    table.write_bytes(b"\xef\xbb\xbf" + table.read_bytes())
    assert import_recordings(**cfg).recordings == 2


# ------------------------------------------------------------------ 6: src_dir optional


def test_files_resolve_against_the_table_folder_without_src_dir(tmp_path, capsys):
    sub = tmp_path / "sub"
    sub.mkdir()
    cfg = _setup(sub)
    cfg.pop("src_dir")
    first = import_recordings(**cfg)  # relative paths: under the table's folder
    rows = _rows()
    rows[0]["path"] = str(sub / "a.npz")  # an absolute path needs no src_dir at all
    pd.DataFrame(rows).to_csv(sub / "abs.csv", index=False)
    again = import_recordings(**{**cfg, "table": str(sub / "abs.csv"),
                                 "out_dir": str(tmp_path / "o2")})
    assert again.dataset_hash == first.dataset_hash
    import_main(["source=files", f"table={sub / 't.csv'}", f"out_dir={tmp_path / 'o3'}",
                 f"window={W}", "progress=false"])
    assert open_dataset(str(tmp_path / "o3")) is not None
    # with src_dir, relative paths are taken under it
    other = tmp_path / "other"
    other.mkdir()
    with pytest.raises(FileNotFoundError, match=f"{other}/a.npz: no such file"):
        import_recordings(**{**cfg, "src_dir": str(other), "out_dir": str(tmp_path / "o4")})


def test_cwru_still_needs_src_dir(tmp_path):
    with pytest.raises(ValueError, match=r"src_dir must be the folder of the CWRU files"):
        import_recordings(out_dir=str(tmp_path / "o"), recordings=[118])


def test_a_scalar_a_semicolon_table_and_an_empty_width_are_named_with_their_fix(tmp_path):
    """What a new user trips on: a file's scalar named as the signal, a table saved with
    semicolons, a healthy row whose defect_mm is left empty."""
    np.savez(tmp_path / "a.npz", acc=_signal(0), rpm=np.array([[1750.0]]))
    rows = _rows()[:1]
    rows[0]["variable"] = "rpm"
    with pytest.raises(ValueError, match=r"a.npz: rpm holds one value \(1750\), not a signal"):
        import_recordings(**_setup(tmp_path, rows))
    cfg = _setup(tmp_path, _rows()[:1])
    text = (tmp_path / "t.csv").read_text().replace(",", ";")
    (tmp_path / "t.csv").write_text(text)
    with pytest.raises(ValueError, match=r"reads as one column: the table is comma-separated"):
        import_recordings(**cfg)
    rows = _rows()[:1]
    rows[0]["defect_mm"] = None
    with pytest.raises(ValueError, match=r"row 1 \(recording [^)]*\): defect_mm is empty.*0 for a healthy"):
        import_recordings(**_setup(tmp_path, rows))
    assert not (tmp_path / "out").exists()
