"""The CWRU table and reader: each quirk of PROVENANCE.md, and each refusal."""

import numpy as np
import pytest
from scipy.io import savemat

from brsbench.datasets.cwru import G, RECORDINGS, cwru_source, load_recording, recordings
from brsbench.generator import characteristic_frequencies, get_bearing
from realdata import CWRU_DIR, needs_cwru


def test_the_table_carries_the_quirks():
    assert RECORDINGS[97].sample_rate_hz == 48000.0 and RECORDINGS[97].condition == "healthy"
    assert RECORDINGS[3005].prefix == "X048" and RECORDINGS[3008].prefix == "X051"
    assert RECORDINGS[3005].path == "extra_028in/3005.mat" and not RECORDINGS[3005].rpm_stored
    assert RECORDINGS[187].rpm == 1749.0 and RECORDINGS[187].defect_mm == 0.3556
    assert {r.number for r in recordings("ball", 12000.0, defect_end="DE")} == (
        {118, 119, 120, 121, 185, 186, 187, 188, 222, 223, 224, 225, 3005, 3006, 3007, 3008})
    assert {r.number for r in recordings(defect_end="FE")} == set(range(282, 294))
    assert RECORDINGS[97].defect_end == "" and RECORDINGS[97].defect_bearing == ""
    assert RECORDINGS[118].defect_bearing == "6205" and RECORDINGS[282].defect_bearing == "6203"
    assert RECORDINGS[3005].sensors == ("DE",) and RECORDINGS[97].sensors == ("DE", "FE")
    assert {r.condition for r in recordings()} == {"healthy", "ball", "inner_race",
                                                   "outer_race"}


def test_refusals_name_the_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="118.mat"):
        load_recording(str(tmp_path), 118)
    savemat(tmp_path / "118.mat", {"X118_FE_time": np.zeros((10, 1))})
    with pytest.raises(ValueError, match=r"118.mat: no variable 'X118_DE_time'.*X118_FE_time"):
        load_recording(str(tmp_path), 118)
    savemat(tmp_path / "119.mat", {"X119_DE_time": np.array([[0.0], [np.nan]])})
    with pytest.raises(ValueError, match="119.mat: X119_DE_time has non-finite samples"):
        load_recording(str(tmp_path), 119)
    with pytest.raises(ValueError, match="not a CWRU recording"):
        load_recording(str(tmp_path), 5)


def test_samples_are_read_in_m_s2(tmp_path):
    savemat(tmp_path / "118.mat", {"X118_DE_time": np.array([[1.0], [-0.5]])})
    x, fs = load_recording(str(tmp_path), 118)
    np.testing.assert_allclose(x, [G, -0.5 * G])
    assert fs == 12000.0


@needs_cwru
@pytest.mark.parametrize("number, n", [(97, 243938), (3005, 120801), (185, 121846)])
def test_the_real_files_read_with_their_lengths(number, n):
    x, fs = load_recording(str(CWRU_DIR), number)
    assert x.size == n and np.isfinite(x).all()
    assert 0.05 < np.sqrt(np.mean(x ** 2)) < 50.0  # m/s^2, not g


@needs_cwru
def test_the_table_knows_every_drive_end_file_of_the_folder():
    """Every 12 kHz drive-end file that the folder holds and its PROVENANCE.md describes is
    in the table with the condition, width, load and speed given there (read from the folder:
    a file added to it is checked without editing this test)."""
    import re

    text = (CWRU_DIR / "PROVENANCE.md").read_text()
    kinds = {"Ball": "ball", "Inner race": "inner_race", "Outer race, centred @6:00": "outer_race"}
    seen = 0
    for m in re.finditer(r"^\| (\d+) \| `([^`]+)` \| 12k Drive End Bearing Fault Data: "
                         r"([^|]+?) \| ([\d.]+) \([\d.]+\) \| (\d) \| (\d+|none[^|]*) \| 12000 \|",
                         text, re.M):
        number, path, kind, inches, load, rpm = m.groups()
        assert (CWRU_DIR / path).is_file(), path
        rec = RECORDINGS[int(number)]
        assert (rec.path, rec.condition, rec.defect_in, rec.load_hp) == (
            path, kinds[kind], float(inches), int(load)), number
        if rpm.isdigit():
            assert rec.rpm == float(rpm), number
        seen += 1
    assert seen >= 40  # 16 ball (4 of them 0.028 in), 12 inner- and 12 outer-race files
    assert len(recordings("inner_race", 12000.0)) == 12
    assert len(recordings("outer_race", 12000.0)) == 12


def test_a_fan_end_source_is_the_6203_at_the_front_read_at_FE():
    """282-293: the defect is in the fan-end 6203; read at its own (fan-end) accelerometer, the
    source names the 6203 (whose lines the labels carry) at the front and the 6205 at the
    rear; read at the drive end it is another recording of the same file (10282)."""
    s = cwru_source(282, "/data")
    assert s.recording == 10282 and s.variable == "X282_DE_time"
    s = cwru_source(282, "/data", "FE")
    assert (s.recording, s.variable, s.bearing, s.defect_bearing) == (
        282, "X282_FE_time", "6203", "front")
    assert (s.front_bearing, s.rear_bearing, s.rpm, s.defect_mm) == ("6203", "6205", 1798.0,
                                                                     0.1778)
    de = cwru_source(118, "/data")  # a drive-end file: as the table has always labelled it
    assert (de.recording, de.bearing, de.front_bearing, de.defect_bearing, de.rear_bearing) == (
        118, "6205", "6203", "rear", "")
    assert cwru_source(118, "/data", "FE").recording == 10118
    h = cwru_source(97, "/data", "FE")  # the healthy file at the fan end: the 6203 watched
    assert (h.recording, h.bearing, h.defect_bearing) == (10097, "6203", "front")
    assert cwru_source(97, "/data").recording == 97


def test_the_6203_lines_are_CWRU_s_multiples():
    """PROVENANCE.md: the fan-end bearing's multiples of fr as CWRU lists them."""
    f = characteristic_frequencies(get_bearing("6203"), 60.0)
    assert f["fb"] == pytest.approx(3.9874, rel=2e-3)
    assert f["fc"] == pytest.approx(0.3817, rel=2e-3)
    assert f["bpfo"] == pytest.approx(3.0530, rel=2e-3)
    assert f["bpfi"] == pytest.approx(4.9469, rel=2e-3)


@needs_cwru
def test_the_table_knows_every_file_of_the_folder():
    """Every .mat under the folder (and extra_028in/) is a row of the table, by its number;
    and each row's file is there."""
    files = {p.relative_to(CWRU_DIR).as_posix() for p in CWRU_DIR.rglob("*.mat")}
    assert files == {r.path for r in RECORDINGS.values()}
    for path in files:
        assert int(path.rsplit("/", 1)[-1][:-4]) in RECORDINGS, path


@needs_cwru
def test_the_fan_end_rows_are_PROVENANCE_s_and_the_files_speeds():
    """Each 12 kHz fan-end row of PROVENANCE.md: condition, width, load, the RPM in the file
    (checked against the file's own XNNNRPM) and its accelerometers."""
    import re

    from scipy.io import loadmat

    text = (CWRU_DIR / "PROVENANCE.md").read_text()
    seen = 0
    for m in re.finditer(r"^\| (\d+) \| `([^`]+)` \| 12k Fan End Bearing Fault Data: Ball "
                         r"\| ([\d.]+) \([\d.]+\) \| (\d) \| (\d+) \| 12000 \| ([^|]+) \|",
                         text, re.M):
        number, path, inches, load, rpm, variables = m.groups()
        rec = RECORDINGS[int(number)]
        assert (rec.path, rec.condition, rec.defect_in, rec.load_hp, rec.rpm) == (
            path, "ball", float(inches), int(load), float(rpm)), number
        assert (rec.defect_end, rec.defect_bearing) == ("FE", "6203")
        assert rec.sensors == tuple(re.findall(r"_([A-Z]{2})_time", variables))
        stored = loadmat(CWRU_DIR / path, variable_names=[f"{rec.prefix}RPM"])
        assert float(stored[f"{rec.prefix}RPM"].ravel()[0]) == rec.rpm, number
        seen += 1
    assert seen == 12
