"""The CWRU bearing recordings: which file is which condition, and how to read one.

The table is the project's transcription of the CWRU Bearing Data Center's listing of the
files it uses (``../shared/data/cwru/PROVENANCE.md``): file number -> condition, defect width,
motor load, the speed stored in the file (or the nominal one where the file has none), the
native sampling rate and the variable prefix. It handles the set's quirks:

- recording 97 (the healthy baseline) is sampled at 48 kHz, not 12 kHz;
- variables are selected by their ``XNNN_`` prefix, which for the 0.028 in files (3005-3008,
  kept under ``extra_028in/``) is ``X048``-``X051``, not their file number, and those files
  store no speed;
- the files are in g; :func:`load_recording` returns m/s^2.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

#: standard gravity, m/s^2 per g (the files' unit)
G = 9.80665
#: CWRU's drive-end bearing and fan-end bearing
DRIVE_END, FAN_END = "6205", "6203"


@dataclass(frozen=True)
class Recording:
    """One CWRU file: its number and path under the data folder, what was seeded, and how it
    was recorded."""

    number: int
    path: str
    condition: str  # healthy, ball, inner_race, outer_race
    defect_in: float  # seeded defect diameter, inches (0 for healthy)
    load_hp: int
    rpm: float
    rpm_stored: bool  # False: the file has no speed; rpm is CWRU's nominal for the load
    sample_rate_hz: float
    prefix: str  # the variables' prefix, XNNN

    @property
    def defect_mm(self) -> float:
        return round(self.defect_in * 25.4, 4)


def _rows() -> list[Recording]:
    rows = [Recording(97, "97.mat", "healthy", 0.0, 0, 1796.0, True, 48000.0, "X097")]
    for size, numbers in ((0.007, (118, 119, 120, 121)), (0.014, (185, 186, 187, 188)),
                          (0.021, (222, 223, 224, 225))):
        for load, (n, rpm) in enumerate(zip(numbers, {0.007: (1796, 1772, 1748, 1722),
                                                      0.014: (1796, 1772, 1749, 1724),
                                                      0.021: (1796, 1774, 1754, 1729)}[size])):
            rows.append(Recording(n, f"{n}.mat", "ball", size, load, float(rpm), True, 12000.0,
                                  f"X{n:03d}"))
    for n, size, rpm in ((122, 0.007, 1796), (189, 0.014, 1797), (226, 0.021, 1797)):
        rows.append(Recording(n, f"{n}.mat", "ball", size, 0, float(rpm), True, 48000.0,
                              f"X{n:03d}"))
    rows.append(Recording(105, "105.mat", "inner_race", 0.007, 0, 1797.0, True, 12000.0, "X105"))
    rows.append(Recording(130, "130.mat", "outer_race", 0.007, 0, 1796.0, True, 12000.0, "X130"))
    for load, (n, prefix, rpm) in enumerate(((3005, "X048", 1797), (3006, "X049", 1772),
                                             (3007, "X050", 1750), (3008, "X051", 1730))):
        rows.append(Recording(n, f"extra_028in/{n}.mat", "ball", 0.028, load, float(rpm), False,
                              12000.0, prefix))
    return rows


#: every recording of the table, by file number
RECORDINGS: dict[int, Recording] = {r.number: r for r in _rows()}


def recordings(condition: str | None = None, sample_rate_hz: float | None = None
               ) -> list[Recording]:
    """The table's recordings, optionally of one condition and one native rate."""
    return [r for r in RECORDINGS.values()
            if (condition is None or r.condition == condition)
            and (sample_rate_hz is None or r.sample_rate_hz == sample_rate_hz)]


def load_recording(src_dir: str, number: int, channel: str = "DE") -> tuple[np.ndarray, float]:
    """The ``channel`` (``DE``, ``FE`` or ``BA``) accelerometer of recording ``number`` under
    ``src_dir``, in m/s^2 (float64), and its native sampling rate (Hz).

    Refuses a missing file, a file without the variable, or non-finite samples, naming the
    file."""
    from scipy.io import loadmat

    if number not in RECORDINGS:
        raise ValueError(f"number={number!r} is not a CWRU recording of the table; known: "
                         f"{sorted(RECORDINGS)}")
    rec = RECORDINGS[number]
    path = os.path.join(src_dir, rec.path)
    if not os.path.isfile(path):
        raise FileNotFoundError(f"{path}: no such file (CWRU recording {number}); check "
                                "src_dir, which should hold the CWRU .mat files")
    data = loadmat(path)
    name = f"{rec.prefix}_{channel}_time"
    if name not in data:
        have = sorted(k for k in data if not k.startswith("__"))
        raise ValueError(f"{path}: no variable {name!r} (the variables are {have}); pick a "
                         "channel among DE, FE and BA that this file has")
    x = np.asarray(data[name], dtype=np.float64).ravel() * G
    if not np.isfinite(x).all():
        raise ValueError(f"{path}: {name} has non-finite samples; the file is damaged")
    return x, rec.sample_rate_hz
