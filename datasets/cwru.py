"""The CWRU bearing recordings: which file is which condition, and how to read one.

The table is the project's transcription of the CWRU Bearing Data Center's listing of the
files it uses (``../shared/data/cwru/PROVENANCE.md``): file number -> condition, defect width,
motor load, the speed stored in the file (or the nominal one where the file has none), the
native sampling rate and the variable prefix. It handles the set's quirks:

- recording 97 (the healthy baseline) is sampled at 48 kHz, not 12 kHz;
- variables are selected by their ``XNNN_`` prefix, which for the 0.028 in files (3005-3008,
  kept under ``extra_028in/``) is ``X048``-``X051``, not their file number, and those files
  store no speed;
- the files are in g; :func:`load_recording` returns m/s^2;
- the fan-end files 282-293 hold a ball defect in the fan-end bearing (the 6203), not the
  drive-end one: each row says which end's bearing holds the seeded defect (``defect_end``),
  and :func:`cwru_source` labels a recording with that bearing's characteristic frequencies.

A recording is one file read at one accelerometer. Its id is the file number when it is read
at the file's own end (the end of its defect; the drive end for the healthy 97, as the table
has always read it), and the number plus :data:`OTHER_END_ID` at the other end: 10097 is 97
read at the fan end, 10118 the drive-end file 118 read at the fan end. Two readings of one
file are one run of the rig: the manifest lists both with the file's sha256, so a benchmark
refuses to train on one and test on the other (``check_real_test_set``).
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
#: each end's bearing, by the name of its accelerometer
END_BEARING = {"DE": DRIVE_END, "FE": FAN_END}
#: where each end's bearing sits on the cwru rotor (conf/rotor/cwru.yaml): the fan end at node
#: 2 (front), the drive end at node 4 (rear); the schema's ``defect_bearing``
END_PLACE = {"DE": "rear", "FE": "front"}
#: a file read at the end opposite its own gets the recording id number + OTHER_END_ID
OTHER_END_ID = 10000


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
    defect_end: str  # DE or FE: the end whose bearing holds the seeded defect; "" for healthy
    sensors: tuple[str, ...]  # the accelerometers the file holds (DE, FE, BA)

    @property
    def defect_mm(self) -> float:
        return round(self.defect_in * 25.4, 4)

    @property
    def own_end(self) -> str:
        """The end the file is read at by default: its defect's (DE for the healthy 97)."""
        return self.defect_end or "DE"

    @property
    def defect_bearing(self) -> str:
        """The bearing with the seeded defect (6205 or 6203); "" for a healthy file."""
        return END_BEARING[self.defect_end] if self.defect_end else ""

    def recording_id(self, sensor: str) -> int:
        """The id of this file read at accelerometer ``sensor`` (module docstring)."""
        other = sensor in END_BEARING and sensor != self.own_end
        return self.number + OTHER_END_ID if other else self.number


# number, file, condition, defect (in), load (hp), rpm, rpm stored in the file, rate (Hz), prefix;
# every fault below the fan-end set is in the drive-end bearing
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
#: the 12 kHz fan-end ball set: the defect in the fan-end bearing (6203); the speed each file
#: stores (XNNNRPM, read from the files: 1798, 1777... where CWRU's nominal is 1797, 1772...)
_FAN_END = [
    (282, "282.mat", "ball", 0.007, 0, 1798, True, 12000, "X282"),
    (283, "283.mat", "ball", 0.007, 1, 1777, True, 12000, "X283"),
    (284, "284.mat", "ball", 0.007, 2, 1755, True, 12000, "X284"),
    (285, "285.mat", "ball", 0.007, 3, 1732, True, 12000, "X285"),
    (286, "286.mat", "ball", 0.014, 0, 1796, True, 12000, "X286"),
    (287, "287.mat", "ball", 0.014, 1, 1775, True, 12000, "X287"),
    (288, "288.mat", "ball", 0.014, 2, 1755, True, 12000, "X288"),
    (289, "289.mat", "ball", 0.014, 3, 1732, True, 12000, "X289"),
    (290, "290.mat", "ball", 0.021, 0, 1796, True, 12000, "X290"),
    (291, "291.mat", "ball", 0.021, 1, 1775, True, 12000, "X291"),
    (292, "292.mat", "ball", 0.021, 2, 1756, True, 12000, "X292"),
    (293, "293.mat", "ball", 0.021, 3, 1734, True, 12000, "X293"),
]


def _sensors(path: str, rate: float) -> tuple[str, ...]:
    """PROVENANCE.md: the 48 kHz files and 97 hold DE and FE only, the 0.028 in files DE only,
    every other file DE, FE and BA."""
    if path.startswith("extra_028in/"):
        return ("DE",)
    return ("DE", "FE") if rate == 48000 else ("DE", "FE", "BA")


def _row(row: tuple, end: str) -> "Recording":
    n, path, cond, d_in, load, rpm, stored, rate, prefix = row
    return Recording(n, path, cond, d_in, load, float(rpm), stored, float(rate), prefix,
                     "" if cond == "healthy" else end, _sensors(path, rate))


#: every recording of the table, by file number
RECORDINGS: dict[int, Recording] = {
    **{row[0]: _row(row, "DE") for row in _TABLE},
    **{row[0]: _row(row, "FE") for row in _FAN_END}}


def recordings(condition: str | None = None, sample_rate_hz: float | None = None,
               defect_end: str | None = None) -> list[Recording]:
    """The table's recordings, optionally of one condition, one native rate and one defect
    end (``DE``, ``FE``; ``""`` for the healthy one)."""
    return [r for r in RECORDINGS.values()
            if (condition is None or r.condition == condition)
            and (sample_rate_hz is None or r.sample_rate_hz == sample_rate_hz)
            and (defect_end is None or r.defect_end == defect_end)]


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
    """CWRU file ``number`` under ``src_dir`` as the package's table labels it, read at the
    ``sensor`` accelerometer (DE, FE or BA) in m/s^2, with the id of that reading (module
    docstring).

    ``bearing`` is the bearing with the seeded defect, whose characteristic frequencies the
    labels carry and the feature models read: the 6205 for a drive-end file, the 6203 for a
    fan-end one (282-293), placed as on the cwru rotor (``defect_bearing`` rear or front). A
    healthy file has no defect; its labels give the bearing of the end it is read at (as a
    generated healthy simulation's give its ``defect_bearing``'s): the 6205 at DE and BA, the
    6203 at FE."""
    r = RECORDINGS[number]
    end = r.defect_end or ("FE" if sensor == "FE" else "DE")
    if end == "DE":  # as the table has always labelled it (the import's hash keeps)
        placed = dict(bearing=DRIVE_END, front_bearing=FAN_END)
    else:
        placed = dict(bearing=FAN_END, front_bearing=FAN_END, rear_bearing=DRIVE_END,
                      defect_bearing="front")
    return Source(recording=r.recording_id(sensor), path=os.path.join(src_dir, r.path),
                  variable=f"{r.prefix}_{sensor}_time", sample_rate_hz=r.sample_rate_hz,
                  rpm=r.rpm, condition=r.condition, defect_mm=r.defect_mm,
                  load_hp=r.load_hp, scale=G, **placed)
