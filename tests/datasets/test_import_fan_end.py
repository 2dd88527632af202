"""brsbench-import's accelerometers: the drive-end import as it was (its bytes' hash pinned),
the fan-end ball files at the fan end, ``near`` (each file at its defect's end, 97 at both),
and the combinations refused by key."""

import numpy as np
import pytest

from brsbench.datasets import load_windows
from brsbench.datasets.cwru import RECORDINGS, recordings
from brsbench.datasets.importer import cwru_sources, import_recordings, to_import_config
from brsbench.datasets.read import read_manifest
from brsbench.datasets.splits import make_split
from brsbench.generator import characteristic_frequencies, get_bearing
from realdata import CWRU_DIR, needs_cwru

FAN_END = set(range(282, 294))


def _sources(**kw):
    return cwru_sources(to_import_config(None, src_dir="/cwru", out_dir="/o", **kw))


def test_the_default_files_of_each_sensor():
    de = _sources()
    assert len(de) == 44 and {s.recording for s in de} == (
        set(RECORDINGS) - FAN_END)  # the 44 of the import as it has always been
    assert all(s.variable.endswith("_DE_time") and s.bearing == "6205" for s in de)
    fe = _sources(cwru_sensor="FE", channel="acc_yh2")
    assert {s.recording for s in fe} == FAN_END | {10097}
    assert all(s.variable.endswith("_FE_time") and s.bearing == "6203"
               and s.defect_bearing == "front" and s.rear_bearing == "6205" for s in fe)
    ba = _sources(cwru_sensor="BA")  # the drive-end files that hold a base accelerometer
    assert {s.recording for s in ba} == {r.number for r in recordings(defect_end="DE")
                                         if "BA" in r.sensors}


def test_near_reads_each_file_at_its_defect_s_end_and_97_at_both():
    near = _sources(cwru_sensor="near")
    by_id = {s.recording: s for s in near}
    assert len(near) == len(RECORDINGS) + 1 and set(by_id) == set(RECORDINGS) | {10097}
    for n, r in RECORDINGS.items():
        end = r.defect_end or "DE"
        assert by_id[n].variable == f"{r.prefix}_{end}_time", n
        assert by_id[n].bearing == {"DE": "6205", "FE": "6203"}[end], n
    assert by_id[10097].variable == "X097_FE_time" and by_id[10097].path == by_id[97].path
    assert (by_id[97].bearing, by_id[10097].bearing) == ("6205", "6203")


@pytest.mark.parametrize("kw, match", [
    (dict(cwru_sensor="FE"), r"channel must be a channel at node 2 with cwru_sensor=FE.*"
                             r"got 'acc_yh4'; pass channel=acc_yh2"),
    (dict(cwru_sensor="DE", channel="acc_yh2"), r"channel must be a channel at node 4 .*"
                                                r"pass channel=acc_yh4"),
    (dict(cwru_sensor="FE", channel="acc_yh2", recordings=[3005]),
     r"recordings\[0\] must be a file holding the FE accelerometer .*holds DE only\), got "
     r"3005; drop 3005 from recordings, or pick cwru_sensor=DE"),
    (dict(cwru_sensor="BA", recordings=[118, 97]),
     r"recordings\[1\] must be a file holding the BA accelerometer .*got 97"),
    (dict(cwru_sensor="XX"), r"cwru_sensor must be one of 'DE', 'FE', 'near', 'BA'"),
])
def test_refusals_name_the_key(kw, match):
    with pytest.raises(ValueError, match=match):
        _sources(**kw)


@needs_cwru
def test_the_drive_end_import_keeps_its_hash(tmp_path):
    """The default import (cwru_sensor=DE, recordings=[]): the 44 files, the hash the
    published sim-to-real results record."""
    rep = import_recordings(src_dir=str(CWRU_DIR), out_dir=str(tmp_path / "de"), progress=False)
    assert (rep.dataset_hash, rep.recordings, rep.rows) == ("f2401c0e85448e8b", 44, 2477)


@needs_cwru
def test_the_fan_end_import_carries_the_6203_and_97_once_per_sensor(tmp_path):
    rep = import_recordings(src_dir=str(CWRU_DIR), out_dir=str(tmp_path / "fe"),
                            cwru_sensor="FE", channel="acc_yh2", progress=False)
    assert rep.recordings == 13 and set(rep.windows) == FAN_END | {10097}
    x, lab = load_windows(str(tmp_path / "fe"))
    t = lab.to_pandas()
    assert x.shape[1:] == (1, 2048)
    first = t.groupby("recording").first()
    assert set(first.front_bearing) == {"6203"} and set(first.defect_bearing) == {"front"}
    want = characteristic_frequencies(get_bearing("6203"), 1798.0)["fb"]
    assert first.loc[282, "fb_hz"] == pytest.approx(want)
    assert (first.loc[10097, "condition"], first.loc[10097, "source_file"]) == ("healthy",
                                                                              "97.mat")
    _, man = read_manifest(str(tmp_path / "fe"))
    assert {s["variable"] for s in man["sources"]} == (
        {f"X{n}_FE_time" for n in FAN_END} | {"X097_FE_time"})


@needs_cwru
def test_two_readings_of_97_are_one_file_to_the_leakage_check_and_the_splits(tmp_path):
    """near holds 97 twice: the manifest lists one sha256 for both, a benchmark training on a
    drive-end import of 97 refuses a fan-end test set holding 10097, and a split keeps 97 and
    10097 on one side."""
    from brsbench.models.benchmark import check_real_test_set

    near = tmp_path / "near"
    import_recordings(src_dir=str(CWRU_DIR), out_dir=str(near), cwru_sensor="near",
                      recordings=[97, 282, 118, 185, 286], progress=False)
    _, man = read_manifest(str(near))
    sha = {s["recording"]: s["sha256"] for s in man["sources"]}
    assert sha[97] == sha[10097] and len(set(sha.values())) == 5
    de = tmp_path / "de"
    import_recordings(src_dir=str(CWRU_DIR), out_dir=str(de), recordings=[97], progress=False)
    fe = tmp_path / "fe"
    import_recordings(src_dir=str(CWRU_DIR), out_dir=str(fe), cwru_sensor="FE",
                      channel="acc_yh2", recordings=[97, 282], progress=False)
    _, man_de = read_manifest(str(de))
    _, man_fe = read_manifest(str(fe))
    with pytest.raises(ValueError, match=r"1 source file\(s\) are in both.*97.mat"):
        check_real_test_set(str(fe), {"real": True}, {**man_fe, "real": True},
                            (str(de), man_de))
    _, lab = load_windows(str(near))
    labels = lab.to_pydict()
    rec = np.asarray(labels["recording"])
    for seed in range(5):
        sp = make_split(labels, "iid", seed=seed, fractions=(0.4, 0.2, 0.4))
        sides = {p for p in ("train", "val", "test")
                 if np.isin(rec[sp.part(p)], [97, 10097]).any()}
        assert len(sides) == 1, (seed, sides)
