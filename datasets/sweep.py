"""The simulations of a dataset: sweep axes to points, points to seeds and shards.

A point is one clean simulation; its ``sim_id`` is its place in the enumeration, which depends
on the sweep alone, and its seed is drawn from ``SeedSequence([config seed, sim_id])``. So the
set of rows of a dataset depends on neither the shard count nor the machine that writes a shard.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import re
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
from scipy.stats import qmc

from brsbench.config import DEFECT_LOCATIONS, GenerateConfig, Range, SystemConfig
from brsbench.errors import UserError, invalid
from brsbench.generator.geometry import get_bearing
from brsbench.generator.simulate import CASE_KEYS

AXES = ("speed_rpm", "defect_mm", "clearance_um")
_UNITS = {"speed_rpm": "rpm", "defect_mm": "mm", "clearance_um": "um", "snr_db": "dB"}


@dataclass(frozen=True)
class SimPoint:
    """One clean simulation of the sweep, with its labels and realism draws."""

    sim_id: int
    speed_rpm: float  # nominal, the label
    defect_mm: float
    clearance_um: float
    replicate: int
    seed: int
    speed_actual_rpm: float  # what was simulated (differs with noise.speed_fluctuation_pct)
    slip_pct: float
    randomized: tuple = ()  # (key, value) of each ``randomize`` entry, in config order
    #: where the defect is (``ball``, ``inner``, ``outer``); ``none`` for a healthy point
    defect_location: str = "ball"

    def case(self) -> dict[str, Any]:
        """The case keys of ``simulate_batch`` that locate the defect: the location of a
        defective point (none for a healthy one, which has no defect to place)."""
        return {} if self.defect_location == "none" else {"defect_location": self.defect_location}


def _fix(key: str) -> str:
    return (f"set sweep.{key} to a list of values in {_UNITS.get(key, '')} ([low, high] when "
            "the axis is in sweep.drawn); see conf/sweep/ and conf/dataset/")


def _values(key: str, spec: list[float]) -> list[float]:
    """An axis of the normalised sweep (its values typed and ranged by the schema): non-empty,
    without repeats."""
    if not spec:
        raise UserError(f"sweep.{key} is empty; give at least one value. {_fix(key)}")
    out = [float(v) for v in spec]
    if len(set(out)) != len(out):
        raise UserError(f"sweep.{key} repeats a value: {out}; use sweep.replicates for repeats")
    return out


def location_axis(cfg: GenerateConfig) -> list[str]:
    """Where the sweep's defects sit (``sweep.defect_location``): non-empty, no repeats, each
    one of ``DEFECT_LOCATIONS`` (the schema checks the elements)."""
    locs = list(cfg.sweep.defect_location)
    fix = (f"give some of {list(DEFECT_LOCATIONS)}, e.g. 'sweep.defect_location=[ball,inner,"
           "outer]' (a healthy point is simulated once, whatever the locations)")
    if not locs:
        raise UserError(f"sweep.defect_location is empty, got []; {fix}")
    if len(set(locs)) != len(locs):
        raise UserError(f"sweep.defect_location repeats a location, got {locs}; {fix}")
    return locs


def swept_locations(cfg: GenerateConfig) -> bool:
    """Whether the dataset sweeps defect locations other than the default (the ball alone):
    only then are its rows labelled with a ``defect_location`` column, so that every dataset
    made before the axis keeps its bytes and its hash."""
    return list(cfg.sweep.defect_location) != ["ball"]


def snr_levels(cfg: GenerateConfig) -> list[float]:
    """The SNRs (dB) every clean simulation is written at; inf = noise-free."""
    return _values("snr_db", cfg.sweep.snr_db)


def _design(kind: str, n: int, d: int, rng: np.random.Generator) -> np.ndarray:
    if kind == "random":
        return rng.random((n, d))
    if kind == "lhs":
        return qmc.LatinHypercube(d=d, seed=rng).random(n)
    raise AssertionError(f"sweep.draw={kind!r} passed the schema's Choice")  # a bug


def sim_seed(base_seed: int, sim_id: int) -> int:
    """The seed of simulation ``sim_id``: phases and measurement noise come from it."""
    return int(np.random.SeedSequence([base_seed, sim_id]).generate_state(1, np.uint32)[0])


def build_points(cfg: GenerateConfig) -> list[SimPoint]:
    """Every simulation of the sweep, validated, in ``sim_id`` order."""
    sw, noise = cfg.sweep, cfg.noise
    rotor = cfg.rotor
    if rotor.defect_bearing not in ("front", "rear"):
        raise UserError(f"rotor.defect_bearing must be 'front' or 'rear', got "
                        f"{rotor.defect_bearing!r}")
    defective = get_bearing(rotor.front_bearing if rotor.defect_bearing == "front"
                            else rotor.rear_bearing,
                            f"rotor.{rotor.defect_bearing}_bearing")
    axes = {k: _values(k, getattr(sw, k)) for k in AXES}
    for i, v in enumerate(axes["defect_mm"]):
        Range(0.0, defective.ball_mm, hi_open=True, unit="mm").check(
            f"sweep.defect_mm[{i}]", v,
            fix=f"a defect must be narrower than the {defective.name}'s balls "
                f"({defective.ball_mm:g} mm); 0 means healthy")
    snr_levels(cfg)
    locations = location_axis(cfg)
    check_randomize(cfg)
    drawn = list(sw.drawn)
    for i, k in enumerate(drawn):
        if k not in AXES:
            raise UserError(f"sweep.drawn[{i}] = {k!r} is not a drawable axis; expected some of "
                            f"{list(AXES)}")
        if len(axes[k]) != 2 or not axes[k][0] < axes[k][1]:
            raise UserError(f"sweep.{k} is drawn (in sweep.drawn), so it must be [low, high] "
                            f"with low < high, got {axes[k]}")
    if len(set(drawn)) != len(drawn):
        raise UserError(f"sweep.drawn repeats an axis: {drawn}")
    ranged = [k for k in AXES if k in drawn]
    if ranged:
        if sw.n_draws < 1:  # typed and ranged by the schema; >= 1 only with a drawn axis
            raise UserError(f"sweep.n_draws must be an integer >= 1 when an axis is a range "
                            f"({', '.join('sweep.' + k for k in ranged)}), got {sw.n_draws!r}")
        rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 0x5EE9]))
        u = _design(sw.draw, sw.n_draws, len(ranged), rng)
        draws = [{k: axes[k][0] + row[j] * (axes[k][1] - axes[k][0])
                  for j, k in enumerate(ranged)} for row in u]
    else:
        draws = [{}]
    grid_keys = [k for k in AXES if k not in drawn]
    combos = list(itertools.product(*(axes[k] for k in grid_keys)))
    points = []
    ranges = randomize_ranges(cfg)
    scales = [r.scale for r in cfg.randomize]
    tied = group_leaders(cfg)
    for drawn in draws:
        for combo, location in _located(combos, grid_keys, drawn, locations):
            values = {**dict(zip(grid_keys, combo)), **drawn}
            for rep in range(sw.replicates):
                sim_id = len(points)
                seed = sim_seed(cfg.seed, sim_id)
                rr = np.random.default_rng(np.random.SeedSequence([cfg.seed, sim_id, 1]))
                fluct, slip = rr.uniform(-1.0, 1.0), rr.uniform(0.0, 1.0)
                randomized = ()
                if cfg.randomize:  # the simulation's own stream, apart from the one above
                    rz = np.random.default_rng(np.random.SeedSequence([cfg.seed, sim_id, 2]))
                    u = rz.random(len(ranges))[tied]  # a group's keys share its first's draw
                    randomized = tuple((key, draw_value(lo, hi, x, scale))
                                       for (key, lo, hi), x, scale in zip(ranges, u, scales))
                speed = float(values["speed_rpm"])
                points.append(SimPoint(
                    sim_id=sim_id, speed_rpm=speed, defect_mm=float(values["defect_mm"]),
                    clearance_um=float(values["clearance_um"]), replicate=rep, seed=seed,
                    speed_actual_rpm=speed * (1.0 + fluct * noise.speed_fluctuation_pct / 100.0),
                    slip_pct=float(slip * noise.slip_pct), randomized=randomized,
                    defect_location=location))
    return points


def _located(combos: list[tuple], grid_keys: list[str], drawn: dict, locations: list[str]):
    """Each grid combination with each defect location, in that order (so a sweep of the
    ball alone enumerates its points as before the axis); a healthy combination (defect_mm
    0) once, located ``none``, whatever the locations."""
    for combo in combos:
        defect = {**dict(zip(grid_keys, combo)), **drawn}["defect_mm"]
        for location in (["none"] if defect == 0 else locations):
            yield combo, location


#: the parts of a case a dataset may randomise per simulation (the sweep's axes are drawn by
#: ``sweep.drawn``, slip and speed fluctuation by ``noise``): the option groups a batch's
#: cases may set each their own (``simulate.CASE_KEYS``), derived from the schema
RANDOMIZABLE = tuple(f.name for f in dataclasses.fields(SystemConfig) if f.name in CASE_KEYS)
_KEY_RE = re.compile(r"^([a-z_][a-z0-9_]*(?:\.[a-z_][a-z0-9_]*)*)(?:\[(\d+)\])?$")


def label_column(key: str) -> str:
    """The label column of a randomised key: ``sensor.freq_hz[0]`` -> ``sensor_freq_hz_0``."""
    return key.replace(".", "_").replace("[", "_").replace("]", "")


def _field(cfg: GenerateConfig, key: str, where: str) -> tuple[Range, list[str], int | None]:
    """The range, the path and the list index of a randomisable key, or a ValueError."""
    m = _KEY_RE.match(key)
    path = m.group(1).split(".") if m else []
    fix = (f"name a numeric key under {', '.join(RANDOMIZABLE)}, such as "
           "rotor.rear_housing.freq_y_hz or sensor.freq_hz[0]")
    if not m or path[0] not in RANDOMIZABLE or len(path) < 2:
        extra = (" (draw the sweep's axes with sweep.drawn)"
                 if path and path[0] in ("speed_rpm", "defect_mm", "clearance_um") else "")
        raise UserError(f"{where}.key = {key!r} is not a randomisable key{extra}; {fix}")
    obj = cfg
    for part in path[:-1]:
        inner = getattr(obj, part, None)
        if not dataclasses.is_dataclass(inner):
            raise UserError(f"{where}.key = {key!r}: {part!r} is not a group of "
                            f"{type(obj).__name__}; {fix}")
        obj = inner
    schema = type(obj)
    fields = {f.name: f for f in dataclasses.fields(schema)}
    f = fields.get(path[-1])
    rng = f.metadata.get("range") if f is not None else None
    if rng is None or rng.integer:
        raise UserError(f"{where}.key = {key!r} is not a real-valued key of "
                        f"{schema.__name__} (its keys are {sorted(fields)}); {fix}")
    index = None if m.group(2) is None else int(m.group(2))
    value = getattr(obj, path[-1])
    name = ".".join(path)
    if isinstance(value, list) and index is None:
        raise UserError(f"{where}.key = {key!r}: {name} is a list; name one element, "
                        f"{name}[i] (the list itself is set in the config)")
    if isinstance(value, list) and index >= len(value):
        raise UserError(f"{where}.key = {key!r}: {name} holds no element {index} (it has "
                        f"{len(value)}); set the list in the config first, then draw an "
                        "element of it")
    if not isinstance(value, list) and index is not None:
        raise UserError(f"{where}.key = {key!r}: {name} is a number, not a list; drop the "
                        f"[{index}]")
    return rng, path, index


def check_randomize(cfg: GenerateConfig) -> None:
    """Every ``randomize`` entry names a real-valued key of the case once, with
    ``low <= high`` both in that key's range."""
    seen = set()
    kinds: dict[str, tuple[int, bool]] = {}  # a group -> its first entry, and whether a fault's
    for i, r in enumerate(cfg.randomize):
        where = f"randomize[{i}]"
        rng, _, _ = _field(cfg, r.key, where)
        if r.key in seen:
            raise UserError(f"{where}.key = {r.key!r} is randomised twice; keep one entry")
        seen.add(r.key)
        for bound in ("low", "high"):
            if getattr(r, bound) is None:
                raise invalid(f"{where}.{bound}", None, f"a number in the range of {r.key}",
                              f"give every randomize entry its key, low and high, e.g. "
                              f"{{key: {r.key}, low: ..., high: ...}}")
        rng.check(f"{where}.low", r.low, fix=f"the range of {r.key}")
        rng.check(f"{where}.high", r.high, fix=f"the range of {r.key}")
        if r.high < r.low:
            raise UserError(f"{where} must have low <= high, got [{r.low:g}, {r.high:g}]; "
                            "swap them")
        if r.group is not None and not (isinstance(r.group, str)
                                        and re.fullmatch(r"[A-Za-z0-9_]+", r.group)):
            raise invalid(f"{where}.group", r.group, "a name of letters, digits and _",
                          "give the entries drawn together one name, e.g. group: damping; "
                          "or leave group out to draw the key alone")
        if r.group is not None:  # the fault's keys are not the rig's: one draw cannot be both
            fault = r.key.startswith("defect_model.")
            first, first_fault = kinds.setdefault(r.group, (i, fault))
            if fault != first_fault:
                raise UserError(
                    f"{where}.group = {r.group!r} joins {r.key} to "
                    f"randomize[{first}].key = {cfg.randomize[first].key}: a group holds either "
                    "the defect's keys (defect_model.*) or the rig's, since a split's rig shift "
                    "reads the rig's alone; give the defect's keys a group of their own")
        if r.scale == "log" and not r.low > 0.0:
            raise invalid(f"{where}.low", r.low, "> 0 with scale: log",
                          f"a log-uniform draw needs a positive range; give {r.key} a low "
                          "above 0, or scale: linear")
        _check_drawn_key_acts(cfg, r.key, where)


#: keys that act only under an option: (key prefix, whether the option is on, what turns it on)
_ACTS_UNDER = (
    ("rotor.front_housing.", lambda c: c.rotor.flexible_housings,
     "rotor.flexible_housings=true (the housings are rigid otherwise)"),
    ("rotor.rear_housing.", lambda c: c.rotor.flexible_housings,
     "rotor.flexible_housings=true (the housings are rigid otherwise)"),
    ("sensor.", lambda c: c.sensor.channel is not None,
     "sensor.channel=<an acc_ channel> (no channel goes through the mount otherwise)"),
    ("defect_model.roughness_", lambda c: c.defect_model.profile == "rough",
     "defect_model.profile=rough (the floor's roughness is the rough profile's)"),
    ("defect_model.jitter_pct", lambda c: c.defect_model.profile == "rough",
     "defect_model.profile=rough (the passes are jittered under it alone)"),
    ("defect_model.exit_fraction", lambda c: c.defect_model.profile == "edge",
     "defect_model.profile=edge (the exit is the edge profile's)"),
)


def _check_drawn_key_acts(cfg: GenerateConfig, key: str, where: str) -> None:
    """A drawn key whose option is off changes no sample, yet its label column would say it
    was simulated (and a split could hold it out): refused, naming what turns it on."""
    for prefix, on, what in _ACTS_UNDER:
        if key.startswith(prefix) and not on(cfg):
            raise UserError(f"{where}.key = {key!r} changes nothing as configured: it acts only "
                            f"with {what}; set that, or drop the entry")


def group_leaders(cfg: GenerateConfig) -> np.ndarray:
    """Per ``randomize`` entry, the index of the entry whose draw it takes: the first entry of
    its ``group``, or its own (drawn alone). Entries of one group take one quantile of their
    own ranges; the other entries' draws are the ones they would have without groups."""
    first: dict[str, int] = {}
    return np.array([i if r.group is None else first.setdefault(r.group, i)
                     for i, r in enumerate(cfg.randomize)], dtype=np.intp)


def draw_value(lo: float, hi: float, u: float, scale: str = "linear") -> float:
    """The value at ``u`` in [0, 1) of a randomised range: ``lo + u (hi - lo)``, or with
    ``scale="log"`` ``lo (hi / lo)^u`` (log-uniform)."""
    if scale == "log":
        return float(lo * (hi / lo) ** u)
    return float(lo + u * (hi - lo))


def randomize_ranges(cfg: GenerateConfig) -> list[tuple[str, float, float]]:
    """``(key, low, high)`` of each ``randomize`` entry as drawn: its range scaled about its
    centre by ``randomize_width``, on a log scale where the range is positive (a frequency,
    a damping ratio, a level: ``[0.01, 0.1]`` at width 2 is ``[0.00316, 0.316]``, a ratio of
    100 for 10, never reaching 0), else linearly (``[-3, 3]`` dB at width 2 is ``[-6, 6]``);
    clipped to the key's own range (an open bound stays just inside). At width 1 the ranges
    as written, bit for bit."""
    out = []
    for i, r in enumerate(cfg.randomize):
        lo, hi = float(r.low), float(r.high)
        w = cfg.randomize_width
        if w != 1.0:
            rng, _, _ = _field(cfg, r.key, f"randomize[{i}]")
            if lo > 0.0:
                c, ratio = math.sqrt(lo * hi), math.sqrt(hi / lo) ** w
                lo, hi = c / ratio, c * ratio
            else:
                c, half = 0.5 * (lo + hi), 0.5 * (hi - lo) * w
                lo, hi = c - half, c + half
            # an open bound is kept by a millionth of the written range (or of the bound)
            inset = 1e-6 * max(float(r.high) - float(r.low), abs(rng.lo or 0.0),
                               abs(rng.hi or 0.0), 1e-12)
            if rng.lo is not None:
                floor = rng.lo + (inset if rng.lo_open else 0.0)
                lo, hi = max(lo, floor), max(hi, floor)
            if rng.hi is not None:
                ceil = rng.hi - (inset if rng.hi_open else 0.0)
                lo, hi = min(lo, ceil), min(hi, ceil)
        out.append((r.key, lo, hi))
    return out


def randomized_case(cfg: GenerateConfig, point: SimPoint) -> dict[str, Any]:
    """The parts of a case (``rotor``, ``sensor``...) that a point's draws change, as nested
    mappings over the config's own values, ready for ``simulate_batch``'s cases."""
    out: dict[str, Any] = {}
    for key, value in point.randomized:
        _, path, index = _field(cfg, key, "randomize")
        node = out.setdefault(path[0], {})
        obj = getattr(cfg, path[0])
        for part in path[1:-1]:
            node = node.setdefault(part, {})
            obj = getattr(obj, part)
        if index is None:
            node[path[-1]] = value
        else:
            items = node.setdefault(path[-1], list(getattr(obj, path[-1])))
            items[index] = value
    return out


def shard_points(points: Sequence[SimPoint], index: int, count: int) -> list[SimPoint]:
    """The points of shard ``index`` of ``count``: every count-th, so costs stay balanced."""
    return [p for p in points if p.sim_id % count == index]


