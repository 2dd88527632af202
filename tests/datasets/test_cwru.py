"""The CWRU table and reader: each quirk of PROVENANCE.md, and each refusal."""

import numpy as np
import pytest
from scipy.io import savemat

from brsbench.datasets.cwru import G, RECORDINGS, load_recording, recordings
from realdata import CWRU_DIR, needs_cwru


def test_the_table_carries_the_quirks():
    assert RECORDINGS[97].sample_rate_hz == 48000.0 and RECORDINGS[97].condition == "healthy"
    assert RECORDINGS[3005].prefix == "X048" and RECORDINGS[3008].prefix == "X051"
    assert RECORDINGS[3005].path == "extra_028in/3005.mat" and not RECORDINGS[3005].rpm_stored
    assert RECORDINGS[187].rpm == 1749.0 and RECORDINGS[187].defect_mm == 0.3556
    assert {r.number for r in recordings("ball", 12000.0)} == (
        {118, 119, 120, 121, 185, 186, 187, 188, 222, 223, 224, 225, 3005, 3006, 3007, 3008})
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
