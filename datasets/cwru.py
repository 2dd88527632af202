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

from brsbench.errors import UserError

from .recording import Source, read_signal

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


# number, file, condition, defect (in), load (hp), rpm, rpm stored in the file, rate (Hz), prefix
_TABLE = [
    (97, "97.mat", "healthy", 0.0, 0, 1796, True, 48000, "X097"),
    (118, "118.mat", "ball", 0.007, 0, 1796, True, 12000, "X118"),
    (119, "119.mat", "ball", 0.007, 1, 1772, True, 12000, "X119"),
    (120, "120.mat", "ball", 0.007, 2, 1748, True, 12000, "X120"),
    (121, "121.mat", "ball", 0.007, 3, 1722, True, 12000, "X121"),
    (185, "185.mat", "ball", 0.014, 0, 1796, True, 12000, "X185"),
    (186, "186.mat", "ball", 0.014, 1, 1772, True, 12000, "X186"),
    (187, "187.mat", "ball", 0.014, 2, 1749, True, 12000, "X187"),
    (188, "188.mat", "ball", 0.014, 3, 1724, True, 12000, "X188"),
    (222, "222.mat", "ball", 0.021, 0, 1796, True, 12000, "X222"),
    (223, "223.mat", "ball", 0.021, 1, 1774, True, 12000, "X223"),
    (224, "224.mat", "ball", 0.021, 2, 1754, True, 12000, "X224"),
    (225, "225.mat", "ball", 0.021, 3, 1729, True, 12000, "X225"),
    (122, "122.mat", "ball", 0.007, 0, 1796, True, 48000, "X122"),
    (189, "189.mat", "ball", 0.014, 0, 1797, True, 48000, "X189"),
    (226, "226.mat", "ball", 0.021, 0, 1797, True, 48000, "X226"),
    (105, "105.mat", "inner_race", 0.007, 0, 1797, True, 12000, "X105"),
    (130, "130.mat", "outer_race", 0.007, 0, 1796, True, 12000, "X130"),
    # the second retrieval: the drive-end inner- and outer-race (centred at 6:00) sets, 0-3 hp
    (106, "106.mat", "inner_race", 0.007, 1, 1772, True, 12000, "X106"),
    (107, "107.mat", "inner_race", 0.007, 2, 1748, True, 12000, "X107"),
    (108, "108.mat", "inner_race", 0.007, 3, 1721, True, 12000, "X108"),
    (169, "169.mat", "inner_race", 0.014, 0, 1796, True, 12000, "X169"),
    (170, "170.mat", "inner_race", 0.014, 1, 1774, True, 12000, "X170"),
    (171, "171.mat", "inner_race", 0.014, 2, 1752, True, 12000, "X171"),
    (172, "172.mat", "inner_race", 0.014, 3, 1728, True, 12000, "X172"),
    (209, "209.mat", "inner_race", 0.021, 0, 1797, True, 12000, "X209"),
    (210, "210.mat", "inner_race", 0.021, 1, 1774, True, 12000, "X210"),
    (211, "211.mat", "inner_race", 0.021, 2, 1752, True, 12000, "X211"),
    (212, "212.mat", "inner_race", 0.021, 3, 1728, True, 12000, "X212"),
    (131, "131.mat", "outer_race", 0.007, 1, 1773, True, 12000, "X131"),
    (132, "132.mat", "outer_race", 0.007, 2, 1750, True, 12000, "X132"),
    (133, "133.mat", "outer_race", 0.007, 3, 1725, True, 12000, "X133"),
    (197, "197.mat", "outer_race", 0.014, 0, 1796, True, 12000, "X197"),
    (198, "198.mat", "outer_race", 0.014, 1, 1772, True, 12000, "X198"),
    (199, "199.mat", "outer_race", 0.014, 2, 1749, True, 12000, "X199"),
    (200, "200.mat", "outer_race", 0.014, 3, 1723, True, 12000, "X200"),
    (234, "234.mat", "outer_race", 0.021, 0, 1796, True, 12000, "X234"),
    (235, "235.mat", "outer_race", 0.021, 1, 1771, True, 12000, "X235"),
    (236, "236.mat", "outer_race", 0.021, 2, 1748, True, 12000, "X236"),
    (237, "237.mat", "outer_race", 0.021, 3, 1721, True, 12000, "X237"),
    # the 0.028 in files: variables X048-X051, no stored speed (CWRU's nominal per load)
    (3005, "extra_028in/3005.mat", "ball", 0.028, 0, 1797, False, 12000, "X048"),
    (3006, "extra_028in/3006.mat", "ball", 0.028, 1, 1772, False, 12000, "X049"),
    (3007, "extra_028in/3007.mat", "ball", 0.028, 2, 1750, False, 12000, "X050"),
    (3008, "extra_028in/3008.mat", "ball", 0.028, 3, 1730, False, 12000, "X051"),
]


#: every recording of the table, by file number
RECORDINGS: dict[int, Recording] = {
    row[0]: Recording(row[0], row[1], row[2], row[3], row[4], float(row[5]), row[6],
                      float(row[7]), row[8]) for row in _TABLE}


def recordings(condition: str | None = None, sample_rate_hz: float | None = None
               ) -> list[Recording]:
    """The table's recordings, optionally of one condition and one native rate."""
    return [r for r in RECORDINGS.values()
            if (condition is None or r.condition == condition)
            and (sample_rate_hz is None or r.sample_rate_hz == sample_rate_hz)]


def load_recording(src_dir: str, number: int, channel: str = "DE") -> tuple[np.ndarray, float]:
    """The ``channel`` (``DE``, ``FE`` or ``BA``) accelerometer of recording ``number`` under
    ``src_dir``, in m/s^2 (float64), and its native sampling rate (Hz): the importer's
    reader (``brsbench.datasets.recording.read_signal``), which refuses a missing, damaged or
    foreign file, a file without the variable, a variable that is not one signal, or samples
    not finite in float32, naming the file."""
    if number not in RECORDINGS:
        raise UserError(f"number={number!r} is not a CWRU recording of the table; known: "
                        f"{sorted(RECORDINGS)}")
    return read_signal(cwru_source(number, src_dir, channel)), RECORDINGS[number].sample_rate_hz


def cwru_source(number: int, src_dir: str, sensor: str = "DE") -> Source:
    """CWRU recording ``number`` under ``src_dir`` as the package's table labels it; the
    variable of the ``sensor`` accelerometer (DE, FE or BA), read in m/s^2."""
    r = RECORDINGS[number]
    return Source(recording=number, path=os.path.join(src_dir, r.path),
                  variable=f"{r.prefix}_{sensor}_time", sample_rate_hz=r.sample_rate_hz,
                  rpm=r.rpm, bearing=DRIVE_END, condition=r.condition,
                  defect_mm=r.defect_mm, load_hp=r.load_hp, scale=G,
                  front_bearing=FAN_END)
