"""Config schemas: the one source of truth for every key, its type, default and range.

Each dataclass mirrors a function signature of the package and is registered with Hydra's
ConfigStore as ``base_<name>``; the YAML files under ``conf/`` name it in their defaults list
and hold presets and overrides only, never a copy of a default. Units live in field names
wherever a number crosses a boundary (``_mm``, ``_um``, ``_rpm``, ``_s``, ``_hz``); fields
without a unit suffix are SI.

A numeric field carries its physical range in its metadata (:class:`Range`). :func:`load`
merges parts (mappings, dataclasses, OmegaConf nodes, Hydra configs) onto a schema by
OmegaConf's rules, which convert every value to its declared type (``4000`` and ``"4000"``
become ``4000.0`` for a float) and refuse a misspelt key by its full name (OmegaConf itself
runs only where a value needs converting or refusing), and then checks every range.
What it returns is the normalised config that everything downstream uses and hashes: two
spellings of one config are one config.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field
from typing import Any, List, Optional

from brsbench.errors import UserError

# --------------------------------------------------------------------------- ranges


@dataclass(frozen=True)
class Range:
    """The values a numeric key may take: ``[lo, hi]`` (open ends as flagged), ``inf`` allowed
    when ``allow_inf``; ``why`` says where the bounds come from, ``fix`` what to pass."""

    lo: Optional[float] = None
    hi: Optional[float] = None
    lo_open: bool = False
    hi_open: bool = False
    unit: str = ""
    allow_inf: bool = False
    integer: bool = False
    why: str = ""
    fix: str = ""

    def describe(self) -> str:
        if self.lo is None and self.hi is None:
            text = "a finite number"
        else:
            lb = "-inf" if self.lo is None else f"{self.lo:g}"
            ub = "inf" if self.hi is None else f"{self.hi:g}"
            text = (f"{'an integer' if self.integer else 'a number'} in "
                    f"{'(' if self.lo_open else '['}{lb}, {ub}{')' if self.hi_open else ']'}")
        if self.unit:
            text += f" {self.unit}"
        if self.allow_inf:
            text += ", or inf"
        return text

    def check(self, key: str, value: Any, fix: str = "") -> float | int:
        """``value`` as a float (an int for ``integer`` ranges), or a ValueError that names the
        key, the value, the range and the fix."""
        bad = isinstance(value, bool)
        v = math.nan
        if not bad:
            try:
                v = float(value)
            except (TypeError, ValueError):
                bad = True
        if not bad and math.isinf(v):
            bad = not (self.allow_inf and v > 0)
        elif not bad:
            bad = (math.isnan(v) or (self.lo is not None and (v < self.lo or
                                                                (self.lo_open and v == self.lo)))
                   or (self.hi is not None and (v > self.hi or (self.hi_open and v == self.hi))))
            bad = bad or (self.integer and v != int(v))
        if bad:
            why = f" ({self.why})" if self.why else ""
            raise UserError(f"{key} must be {self.describe()}{why}, got {value!r}; "
                            f"{fix or self.fix or 'pass a value in that range'}")
        return int(v) if self.integer else v


@dataclass(frozen=True)
class Choice:
    """The values a string key may take, each with what it means (``values``: name ->
    meaning); ``fix`` says what to pass. Checked by :func:`load` with the message shape of
    :class:`Range`."""

    values: tuple
    fix: str = ""

    def describe(self) -> str:
        names = [v for v, _ in self.values]
        return "one of " + ", ".join(repr(v) for v in names)

    def check(self, key: str, value: Any, fix: str = "") -> str:
        """``value``, or a ValueError that names the key, the value, the choices and the fix."""
        if value not in [v for v, _ in self.values]:
            meanings = "; ".join(f"{v}: {m}" for v, m in self.values if m)
            raise UserError(f"{key} must be {self.describe()}, got {value!r}; "
                            f"{fix or self.fix or meanings or 'pick one of them'}")
        return value


def _choice(default: str, *values: tuple, fix: str = "") -> Any:
    """A string field whose value is one of ``values`` (``(name, meaning)`` pairs)."""
    return field(default=default, metadata={"choice": Choice(tuple(values), fix)})


def _num(default: Any, lo=None, hi=None, *, unit: str = "", lo_open: bool = False,
         hi_open: bool = False, allow_inf: bool = False, why: str = "", fix: str = "",
         integer: bool = False) -> Any:
    """A dataclass field with its range; a list default makes every element ranged."""
    rng = Range(lo, hi, lo_open, hi_open, unit, allow_inf, integer, why, fix)
    if isinstance(default, list):
        return field(default_factory=lambda: list(default), metadata={"range": rng})
    return field(default=default, metadata={"range": rng})


def _int(default: Any, lo=None, hi=None, **kw: Any) -> Any:
    return _num(default, lo, hi, integer=True, **kw)


def _like(cls: type, name: str) -> Any:
    """A field with the default and range of ``cls.name``: one definition for a key that two
    schemas share."""
    f = next(f for f in dataclasses.fields(cls) if f.name == name)
    if f.default_factory is not dataclasses.MISSING:
        return field(default_factory=f.default_factory, metadata=f.metadata)
    return field(default=f.default, metadata=f.metadata)


_VERIFIED_SPEED = "the model is verified up to 50,000 rpm, docs/model.md section 6"
_SEED = dict(why="seeds are non-negative integers", fix="pass e.g. seed=0")

#: field metadata of an option group that one batch of simulations shares (the kernel's
#: tolerances): no case of a batch, so no simulation of a dataset, may set its own
BATCH_WIDE = "batch_wide"
#: field metadata of a key added after the first datasets were written: a dataset leaves it
#: out of its content, so of its hash, while it is at its default (an option at its default
#: changes no row), so that every existing dataset keeps its hash
OPTIONAL = "optional"

# --------------------------------------------------------------------------- schemas


@dataclass
class BearingConfig:
    """An angular-contact (or deep-groove) ball bearing; one YAML file of ``conf/bearing/``.

    The pitch diameter is ``pitch_mm`` when given, else the mean of the two raceway diameters
    (the paper's table 1 gives raceways, not the pitch).
    """

    name: str = "???"
    ball_mm: float = _num(math.nan, 0.5, 200.0, unit="mm", why="a rolling ball's diameter")
    n_balls: int = _int(0, 3, 100)
    contact_angle_deg: float = _num(0.0, 0.0, 60.0, hi_open=True, unit="degrees")
    inner_raceway_mm: Optional[float] = _num(None, 1.0, 2000.0, unit="mm")
    outer_raceway_mm: Optional[float] = _num(None, 1.0, 2000.0, unit="mm")
    pitch_mm: Optional[float] = _num(None, 1.0, 2000.0, unit="mm")
    bore_mm: Optional[float] = _num(None, 1.0, 2000.0, unit="mm")
    outer_mm: Optional[float] = _num(None, 1.0, 2000.0, unit="mm")
    f_i: float = _num(0.52, 0.5, 1.0, lo_open=True,
                      why="groove radius / ball diameter, above 0.5 for a ball to fit")
    f_o: float = _num(0.53, 0.5, 1.0, lo_open=True,
                      why="groove radius / ball diameter, above 0.5 for a ball to fit")
    youngs_modulus_pa: float = _num(2.08e11, 1e9, 1e12, unit="Pa")
    poisson: float = _num(0.3, 0.0, 0.5, hi_open=True)


_ROTOR_FIX = "check rotor.* (SI units: kg, N/m, N s/m)"
_HOUSING_FIX = ("a housing is a mass on springs to the foundation, given by its mass and its own "
                "(uncoupled) frequency and damping ratio per direction; docs/model.md section 10")


@dataclass
class HousingConfig:
    """A bearing's housing (docs/model.md section 10): a mass on a spring and a damper to the
    foundation in x and in y, given modally. ``freq_x_hz``/``freq_y_hz`` are the housing's own
    frequencies on its foundation, ``sqrt(k / mass) / 2 pi`` (the journal and the balls not
    attached); ``zeta_x``/``zeta_y`` the damping ratios, ``c = 2 zeta mass 2 pi f``."""

    mass_kg: float = _num(2.0, 0.01, 1000.0, unit="kg", fix=_HOUSING_FIX)
    freq_x_hz: float = _num(3000.0, 1.0, 1e6, unit="Hz", fix=_HOUSING_FIX)
    freq_y_hz: float = _num(3000.0, 1.0, 1e6, unit="Hz", fix=_HOUSING_FIX)
    zeta_x: float = _num(0.05, 0.0, 1.0, fix=_HOUSING_FIX)
    zeta_y: float = _num(0.05, 0.0, 1.0, fix=_HOUSING_FIX)


@dataclass
class RotorConfig:
    """The five-mass rotor of docs/model.md section 2 and the choice of bearings.

    ``front_bearing``/``rear_bearing`` are names of files in ``conf/bearing/`` (``7012C``), paths
    to such a YAML file, or a mapping with the fields of :class:`BearingConfig`.
    ``series`` picks how the inner and outer Hertz contacts combine: ``harris`` (the consistent
    form, default) or ``paper_eq3`` (the paper's eq. 3 as printed, about 1.7 times stiffer).
    """

    masses_kg: List[float] = _num([1.5, 2.0, 4.0, 1.5, 1.0], 0.01, 1000.0, unit="kg",
                                  fix=_ROTOR_FIX)
    k12: float = _num(1.0e8, 1e5, 1e11, unit="N/m", fix=_ROTOR_FIX)  # shaft stiffness, nodes 1-2
    k23: float = _num(1.0e8, 1e5, 1e11, unit="N/m", fix=_ROTOR_FIX)
    k34: float = _num(1.0e8, 1e5, 1e11, unit="N/m", fix=_ROTOR_FIX)
    k45: float = _num(1.0e8, 1e5, 1e11, unit="N/m", fix=_ROTOR_FIX)
    c12: float = _num(600.0, 0.0, 1e6, unit="N s/m", fix=_ROTOR_FIX)  # shaft damping
    c23: float = _num(600.0, 0.0, 1e6, unit="N s/m", fix=_ROTOR_FIX)
    c34: float = _num(600.0, 0.0, 1e6, unit="N s/m", fix=_ROTOR_FIX)
    c45: float = _num(600.0, 0.0, 1e6, unit="N s/m", fix=_ROTOR_FIX)
    c_n: float = _num(500.0, 0.0, 1e6, unit="N s/m", fix=_ROTOR_FIX)  # bearing damping
    e_um: float = _num(5.0, 0.0, 10000.0, unit="um", fix=_ROTOR_FIX)  # unbalance, nodes 1, 3, 5
    g: float = _num(9.81, 0.0, 100.0, unit="m/s^2", fix=_ROTOR_FIX)  # gravity along -y
    front_bearing: Any = "7012C"  # at node 2
    rear_bearing: Any = "7009C"  # at node 4
    defect_bearing: str = _choice("rear", ("front", "the bearing at node 2"),
                                  ("rear", "the bearing at node 4"))
    series: str = _choice("harris", ("harris", "the consistent series combination (default)"),
                          ("paper_eq3", "the paper's eq. 3 as printed"))
    # the RMS spread of the test bearing's (defect_bearing's) ball diameters about their mean,
    # um (docs/model.md section 17); 0: equal balls, the paper's model
    ball_size_um: float = field(default=0.0, metadata={
        "range": Range(0.0, 10.0, unit="um",
                       fix="ISO 3290 ball grades spread by about 0.05-1 um; 0 turns it off"),
        OPTIONAL: True})
    # the load the rotor puts on its bearings swinging with the shaft (docs/model.md section
    # 20): the rotor masses' weight times 1 + sum_h r_h cos(h w t + phi_h), r_h the h-th
    # entry (at most 8), phases drawn per simulation; [] (default): the paper's constant
    # weight. Added after datasets were written: left out of a dataset's content at default
    load_modulation: List[float] = field(default_factory=list, metadata={
        "range": Range(0.0, 1.0, fix="each entry a depth r_h of the load's swing at h times "
                       "the shaft speed, 0-1; docs/model.md section 20"), OPTIONAL: True})
    # rigid housings (false: the paper's model) or a housing mass per bearing in the state
    flexible_housings: bool = field(default=False, metadata={OPTIONAL: True})
    front_housing: HousingConfig = field(default_factory=HousingConfig,
                                         metadata={OPTIONAL: True})
    rear_housing: HousingConfig = field(default_factory=HousingConfig,
                                        metadata={OPTIONAL: True})


_SENSOR_FIX = ("the mount is a sum of modes, one (freq_hz, zeta, gain) each; "
               "docs/model.md section 11")
#: the most mount modes a sensor path may have (each adds two states)
MAX_SENSOR_MODES = 4


@dataclass
class SensorConfig:
    """The path from a housing to the sensor (docs/model.md section 11): the acceleration
    channel ``channel`` is recorded through ``H(s) = direct + sum_k gain_k w_k^2 /
    (s^2 + 2 zeta_k w_k s + w_k^2)``, ``w_k = 2 pi freq_hz[k]``, integrated with the rotor.
    ``channel: null`` (default) records every channel as it is."""

    channel: Optional[str] = None
    direct: float = _num(1.0, -1e3, 1e3, fix=_SENSOR_FIX)
    freq_hz: List[float] = _num([], 1.0, 1e6, unit="Hz", fix=_SENSOR_FIX)
    zeta: List[float] = _num([], 0.0, 1.0, lo_open=True, fix=_SENSOR_FIX)
    gain: List[float] = _num([], -1e3, 1e3, fix=_SENSOR_FIX)


_DEFECT_FIX = "see docs/model.md section 12 for the defect models"


@dataclass
class DefectModelConfig:
    """How the defect excites the contact (docs/model.md sections 5, 12 and 14).

    ``profile``: ``paper`` (eq. 1, default); ``edge``: the ball drops into the pit as in eq. 1,
    rests at its deepest point and is pushed back out along a straight return over the last
    ``exit_fraction`` of the window's second half: an edge impact whose rate grows with the
    defect's width and the speed (0.5 returns at the pivot's rate ``L w_b / 2``); ``rough``:
    eq. 1's pit seen through the Hertz contact's width at the ball's load (the depth averaged
    over the contact), with a rough floor (``roughness_um`` RMS, correlation length
    ``roughness_corr_um``) and each pass's start jittered by random slip (``jitter_pct`` of
    the pass period, RMS: a ball defect's pass, or a race defect's ball spacing).
    ``contact_share``: the share of passes on which the wandering spin axis brings a ball
    defect into the contact track (1: every pass, the paper); ``wander_hz``: the bandwidth of
    that slow random wander. ``outer_angle_deg``: where an outer-race defect sits (-90: the
    bottom, the centre of the load zone under gravity); an inner-race defect turns with the
    shaft from an angle drawn from the simulation's seed.
    """

    profile: str = _choice("paper", ("paper", "eq. 1 (default)"),
                           ("edge", "eq. 1 going in, an exit-edge impact coming out"),
                           ("rough", "eq. 1 seen through the contact's width, a rough floor "
                                     "and jittered passes"),
                           fix="docs/model.md sections 12 and 14 describe each")
    exit_fraction: float = _num(0.5, 0.0, 1.0, lo_open=True, fix=_DEFECT_FIX)
    contact_share: float = _num(1.0, 0.0, 1.0, fix=_DEFECT_FIX)
    wander_hz: float = _num(2.0, 0.0, 1000.0, lo_open=True, unit="Hz", fix=_DEFECT_FIX)
    # added after datasets were written with this group set: left out of a dataset's content
    # while at their defaults
    roughness_um: float = field(default=1.0, metadata={
        "range": Range(0.0, 100.0, unit="um", fix=_DEFECT_FIX), OPTIONAL: True})
    roughness_corr_um: float = field(default=50.0, metadata={
        "range": Range(1.0, 10000.0, unit="um", fix=_DEFECT_FIX), OPTIONAL: True})
    jitter_pct: float = field(default=1.0, metadata={
        "range": Range(0.0, 10.0, unit="%", fix=_DEFECT_FIX), OPTIONAL: True})
    outer_angle_deg: float = field(default=-90.0, metadata={
        "range": Range(-360.0, 360.0, unit="deg", fix=_DEFECT_FIX), OPTIONAL: True})


#: where a defect may sit; ``none`` is the label of a healthy row, not a config value
DEFECT_LOCATIONS = ("ball", "inner", "outer")
_LOCATION = Choice((("ball", "ball 0 of the defective bearing (the paper)"),
                    ("inner", "the inner race, turning with the shaft"),
                    ("outer", "the outer race, at defect_model.outer_angle_deg")),
                   fix="docs/model.md section 14")


_CHAIN_FIX = "see docs/model.md section 13 for the measurement chain"


@dataclass
class MeasurementConfig:
    """The measurement chain of the acceleration channels, beside ``snr_db``'s white noise
    (docs/model.md section 13); off at its defaults. Levels are RMS in m/s^2.

    A background noise of power spectral density ``~ 1/f^background_alpha`` between
    ``background_low_hz`` and ``background_high_hz`` (null: Nyquist) at ``background_rms``,
    ``background_structure_share`` of its power a broadband force on the recorded housing
    seen through that housing's mode and the sensor path, the rest added at the output, its
    level modulated at the shaft's harmonics by ``background_shaft_modulation`` (depth m_h at
    h fs);
    ``shaft_harmonics`` tones at ``h fs`` of RMS ``shaft_tone_rms / h``; ``line_harmonics`` tones
    at ``h line_hz`` of RMS ``line_tone_rms / h``; tones at ``tones_hz`` of RMS ``tones_rms``,
    each amplitude-modulated at twice the supply frequency when ``tones_sidebands`` > 0 (its
    sideband pairs at ``+- 2 k line_hz``, pair k at ``tones_sideband_ratio^k`` of the tone);
    then the sensor's gain error ``gain_db``; then the acquisition's roll-off, an
    ``rolloff_order``-th order Butterworth magnitude above ``rolloff_hz`` (null: none). Random
    phases and the background come from the simulation's seed.
    """

    background_rms: float = _num(0.0, 0.0, 1e6, unit="m/s^2", fix=_CHAIN_FIX)
    background_alpha: float = _num(1.0, -2.0, 4.0, fix=_CHAIN_FIX)
    background_low_hz: float = _num(10.0, 0.0, 1e7, unit="Hz", fix=_CHAIN_FIX)
    background_high_hz: Optional[float] = _num(None, 0.0, 1e7, lo_open=True, unit="Hz",
                                               fix=_CHAIN_FIX)
    # the share of the background's power that is a broadband force on the recorded housing,
    # read through the housing's own mode and the sensor path; the rest is added at the
    # output as before (docs/model.md section 13). Added after datasets were written: left
    # out of a dataset's content while at its default
    background_structure_share: float = field(default=0.0, metadata={
        "range": Range(0.0, 1.0, fix=_CHAIN_FIX), OPTIONAL: True})
    # the background's level cyclostationary at the shaft's rate: the background times
    # max(0, 1 + sum_h m_h cos(2 pi h fs t + phi_h)), m_h the h-th entry, renormalised to
    # background_rms (a load that turns with the shaft, an unbalance's at 1x, a misaligned
    # coupling's at 2x, modulates what the structure carries; docs/model.md section 13).
    # Added after datasets were written: left out of a dataset's content while at default
    background_shaft_modulation: List[float] = field(default_factory=list, metadata={
        "range": Range(0.0, 1.0, fix=_CHAIN_FIX), OPTIONAL: True})
    shaft_harmonics: int = _int(0, 0, 100, fix=_CHAIN_FIX)
    shaft_tone_rms: float = _num(0.0, 0.0, 1e6, unit="m/s^2", fix=_CHAIN_FIX)
    line_hz: float = _num(60.0, 1.0, 1e4, unit="Hz", fix=_CHAIN_FIX)
    line_harmonics: int = _int(0, 0, 100, fix=_CHAIN_FIX)
    line_tone_rms: float = _num(0.0, 0.0, 1e6, unit="m/s^2", fix=_CHAIN_FIX)
    tones_hz: List[float] = _num([], 0.0, 1e7, lo_open=True, unit="Hz", fix=_CHAIN_FIX)
    tones_rms: List[float] = _num([], 0.0, 1e6, unit="m/s^2", fix=_CHAIN_FIX)
    # an electrical machine's tones come modulated at twice the supply frequency (the
    # magnetic force goes with the flux squared): pairs of sidebands at +- 2 k line_hz around
    # each of tones_hz, pair k at tones_sideband_ratio^k of its tone (docs/model.md section
    # 13). Added after datasets were written: left out of a dataset's content while at default
    tones_sidebands: int = field(default=0, metadata={
        "range": Range(0, 20, integer=True, fix=_CHAIN_FIX), OPTIONAL: True})
    tones_sideband_ratio: float = field(default=0.5, metadata={
        "range": Range(0.0, 1.0, fix=_CHAIN_FIX), OPTIONAL: True})
    gain_db: float = _num(0.0, -40.0, 40.0, unit="dB", fix=_CHAIN_FIX)
    # the acquisition's roll-off (the accelerometer's and the DAQ's anti-alias response above
    # the usable band): the magnitude of an n-th order Butterworth low-pass at rolloff_hz;
    # null: none. Added after datasets were written with this group set: left out of a
    # dataset's content while at its default
    rolloff_hz: Optional[float] = field(default=None, metadata={
        "range": Range(0.0, 1e7, lo_open=True, unit="Hz", fix=_CHAIN_FIX), OPTIONAL: True})
    rolloff_order: int = field(default=4, metadata={
        "range": Range(1, 16, integer=True, fix=_CHAIN_FIX), OPTIONAL: True})


@dataclass
class IntegratorConfig:
    """How the equations of motion are integrated.

    ``dopri5``: adaptive Dormand-Prince 5(4) with dense output and steps that land on the
    defect-window edges; error per component below ``atol + rtol |y|`` with ``atol_disp_m`` for
    displacements and ``atol_vel_m_s`` for velocities. ``rk4``: classical fixed-step Runge-Kutta,
    ``substeps`` steps per internal sample interval (also split at defect-window edges), the
    reference mode.
    """

    method: str = _choice("dopri5", ("dopri5", "the adaptive default"),
                          ("rk4", "the fixed-step reference"))
    rtol: float = _num(1.0e-8, 1e-14, 1e-1, why="dopri5's relative tolerance")
    atol_disp_m: float = _num(1.0e-12, 0.0, 1e-3, lo_open=True, unit="m")
    atol_vel_m_s: float = _num(1.0e-9, 0.0, 1.0, lo_open=True, unit="m/s")
    substeps: int = _int(2, 1, 10000, fix="rk4 takes this many steps per internal sample "
                                          "interval")
    max_steps: int = _int(100_000_000, 1, 10**12, fix="raise it")


# Ranges shared by a case and by the sweep axes that produce cases.
_SPEED = dict(lo=0.0, hi=50000.0, lo_open=True, unit="rpm", why=_VERIFIED_SPEED)
_CLEARANCE = dict(lo=0.0, hi=50.0, unit="um",
                  why="a ball bearing's radial internal clearance is a few to tens of um")
#: the speeds the model is verified at, for a speed from anywhere (an imported recording)
SPEED_RANGE = Range(**_SPEED)
_SNR = dict(lo=-60.0, hi=200.0, unit="dB", allow_inf=True, fix="pass a level in dB, or inf "
                                                                "for no noise")
_SLIP = dict(lo=0.0, hi=20.0, hi_open=True, unit="%",
             why="ball slip is a few percent at most; 0 means pure rolling")


@dataclass
class RecordingConfig:
    """How a simulation is recorded: the keys that :class:`SimulateConfig` (one case) and
    :class:`GenerateConfig` (a dataset) share by inheritance, so that one definition gives
    both their names, defaults and ranges, and ``brsbench.datasets.write.simulate_kwargs``
    carries every one of them from a dataset to its simulations."""

    duration_s: float = _num(1.0, 0.0, 3600.0, lo_open=True, unit="s")
    settle_s: float = _num(0.2, 0.0, 600.0, unit="s")
    sample_rate_hz: float = _num(25600.0, 100.0, 1e7, unit="Hz",
                                 fix="pass the output sampling rate in Hz, e.g. 25600")
    oversample: int = _int(4, 1, 64, fix="the record is made at oversample x sample_rate_hz "
                                         "and decimated (default 4)")
    channels: List[str] = field(default_factory=lambda: ["acc_x4", "acc_y4"])




@dataclass
class SystemConfig:
    """The modelled system and its integration: the option groups that :class:`SimulateConfig`
    and :class:`GenerateConfig` share by inheritance (``rotor.*``, ``sensor.*``...). A group
    not marked :data:`BATCH_WIDE` may differ from case to case of a batch
    (``brsbench.generator.simulate.CASE_KEYS``) and so be randomised per simulation
    (``brsbench.datasets.sweep.RANDOMIZABLE``)."""

    rotor: RotorConfig = field(default_factory=RotorConfig)
    integrator: IntegratorConfig = field(default_factory=IntegratorConfig,
                                         metadata={BATCH_WIDE: True})
    sensor: SensorConfig = field(default_factory=SensorConfig, metadata={OPTIONAL: True})
    defect_model: DefectModelConfig = field(default_factory=DefectModelConfig, metadata={OPTIONAL: True})
    measurement: MeasurementConfig = field(default_factory=MeasurementConfig, metadata={OPTIONAL: True})


@dataclass
class SimulateConfig(SystemConfig, RecordingConfig):
    """One simulated case and how it is recorded: the arguments of ``brsbench.generator.simulate``.

    Defaults are the project's default case: 4000 rpm, a 0.3 mm ball defect on the rear bearing,
    1 um radial clearance, no noise, accelerations x and y at node 4, 1 s at 25,600 Hz after
    0.2 s of settling, recorded internally at ``oversample`` times the output rate and decimated
    through a linear-phase anti-aliasing filter. ``defect_mm`` must also stay below the ball
    diameter of the defective bearing (checked where the bearing is known). The recording keys
    come from :class:`RecordingConfig`, the option groups from :class:`SystemConfig`; the keys
    declared here are those of the case.
    """

    speed_rpm: float = _num(4000.0, **_SPEED, fix="pass the shaft speed in rpm, e.g. 4000")
    defect_mm: float = _num(0.3, 0.0, 200.0, unit="mm", fix="0 means healthy")
    clearance_um: float = _num(1.0, **_CLEARANCE, fix="pass the radial internal clearance in "
                                                      "micrometres, e.g. 1.0")
    snr_db: float = _num(math.inf, **_SNR)
    seed: int = _int(0, 0, 2**63 - 1, **_SEED)
    slip_pct: float = _num(0.0, **_SLIP)  # cage and balls this much slower than pure rolling
    # where the defect is: on ball 0 of the defective bearing (the paper), or on its inner or
    # outer race (docs/model.md section 14)
    defect_location: str = field(default="ball", metadata={"choice": _LOCATION,
                                                           OPTIONAL: True})


_AXIS_FIX = ("set it to a list of values ([low, high] when the axis is in sweep.drawn); see "
             "conf/sweep/ and conf/dataset/")


@dataclass
class SweepConfig:
    """The simulations of a dataset: axes crossed as a grid, some of them drawn within ranges.

    ``speed_rpm``, ``defect_mm`` and ``clearance_um`` are lists of values, crossed as a grid.
    An axis named in ``drawn`` is a range instead, its list ``[low, high]``: the drawn axes are
    sampled together, ``n_draws`` points by ``draw`` (``random``: independent uniform draws;
    ``lhs``: a Latin hypercube), and crossed with the grid axes. Every point is simulated
    ``replicates`` times with fresh random phases. ``snr_db`` is applied at write time: each
    clean simulation is written once per SNR, without being simulated again. ``defect_mm`` 0
    means healthy. Each value has the range of its :class:`SimulateConfig` key.
    """

    speed_rpm: List[float] = _num([4000.0], **_SPEED, fix=_AXIS_FIX)
    defect_mm: List[float] = _num([0.0, 0.15, 0.3, 0.6], 0.0, 200.0, unit="mm", fix=_AXIS_FIX)
    clearance_um: List[float] = _num([1.0], **_CLEARANCE, fix=_AXIS_FIX)
    snr_db: List[float] = _num([math.inf], **_SNR)
    # where the defects are, crossed with the grid (a healthy point, defect_mm 0, is simulated
    # once whatever the locations); added after datasets were written: left out of a
    # dataset's content while at its default
    defect_location: List[str] = field(default_factory=lambda: ["ball"],
                                       metadata={"choice": _LOCATION, OPTIONAL: True})
    drawn: List[str] = field(default_factory=list)
    draw: str = _choice("lhs", ("lhs", "a Latin hypercube over the drawn axes"),
                        ("random", "each point drawn independently"))
    n_draws: int = _int(0, 0, 10**7)
    replicates: int = _int(1, 1, 10**6, fix="every point is simulated this many times")


@dataclass
class NoiseConfig:
    """Optional realism, off by default and labelled in every row when on.

    ``speed_fluctuation_pct``: each simulation runs at its nominal speed times ``1 + d``, with
    ``d`` uniform in +-pct/100 (rows keep the nominal ``speed_rpm``; ``speed_actual_rpm`` holds
    the truth). ``slip_pct``: each simulation's cage and balls run slower than pure rolling by a
    slip drawn uniformly in [0, pct] percent (column ``slip_pct``). Measurement noise itself is
    the sweep's ``snr_db`` axis.
    """

    speed_fluctuation_pct: float = _num(0.0, 0.0, 20.0, hi_open=True, unit="%",
                                        fix="0 turns it off")
    slip_pct: float = _num(0.0, **_SLIP, fix="0 turns it off")


@dataclass
class RandomizeConfig:
    """One key of every simulation drawn in ``[low, high]`` from the simulation's own seed
    stream (domain randomisation): ``key`` is a numeric key of the case, such as
    ``rotor.rear_housing.freq_y_hz``, ``sensor.freq_hz[0]`` or ``measurement.gain_db``, and is
    written as the label column named by the key with ``_`` for ``.`` and ``[i]``. ``scale``:
    ``linear`` draws it uniformly, ``log`` log-uniformly (its logarithm uniform; ``low`` > 0),
    the draw for a positive quantity known to within a factor rather than a difference: each
    factor of the range as likely as any other. ``group``: entries of one group share one draw
    (each takes the same quantile of its own range): keys set by one physical cause, such as
    the damping ratios of one rig's modes (docs/model.md section 18); null: drawn alone."""

    key: str = "???"
    low: Optional[float] = _num(None)  # both required: an entry without one is refused
    high: Optional[float] = _num(None)
    scale: str = _choice("linear", ("linear", "uniform in [low, high]"),
                         ("log", "log-uniform in [low, high], low > 0"))
    group: Optional[str] = None


@dataclass
class ShardConfig:
    """``index``: the one shard this job writes (None: every shard, in this process)."""

    index: Optional[int] = _int(None, 0, 10**6)
    count: int = _int(4, 1, 10**6)


@dataclass
class GenerateConfig(SystemConfig, RecordingConfig):
    """``brsbench-generate``: a dataset of labelled windows in Parquet shards under ``out_dir``.

    The recording keys (``duration_s`` ... ``channels``, :class:`RecordingConfig`) and the
    option groups (``rotor`` ... ``measurement``, :class:`SystemConfig`) are those of
    :class:`SimulateConfig`, inherited; ``window`` cuts each record into non-overlapping
    windows of that many samples.
    """

    name: str = "custom"
    out_dir: str = "???"
    overwrite: bool = False
    seed: int = _int(0, 0, 2**63 - 1, **_SEED)
    window: int = _int(2048, 16, 10**8)
    batch_size: int = _int(8, 1, 4096)
    n_threads: Optional[int] = _int(None, 1, 4096, fix="pass null to use every core")
    progress: bool = True
    stats: bool = True  # stats.json and the card's statistics, when the dataset completes
    shard: ShardConfig = field(default_factory=ShardConfig)
    sweep: SweepConfig = field(default_factory=SweepConfig)
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    randomize: List[RandomizeConfig] = field(default_factory=list, metadata={OPTIONAL: True})
    # every randomize range scaled about its centre (clipped to its key's range): 1 the ranges
    # as written, 0.5 half as wide, 2 twice; what a board's sensitivity to them is read with
    randomize_width: float = field(default=1.0, metadata={
        "range": Range(0.0, 10.0, lo_open=True,
                       fix="a factor, e.g. 0.5 (narrower) or 1.5 (wider)"),
        OPTIONAL: True})
    # the target's healthy history (datasets/history.py, docs/model.md section 15): a real
    # dataset by brsbench-import whose healthy windows are the background of every row, each
    # defective row adding the simulated defect's contribution at the sensor (the defective
    # simulation minus the same seed's healthy one) times a severity factor; null: off
    background_dir: Optional[str] = field(default=None, metadata={OPTIONAL: True})
    # the share of each healthy recording's windows, from its start, used as history (the
    # rest stays for testing and is never a background)
    background_fraction: float = field(default=0.5, metadata={
        "range": Range(0.0, 1.0, lo_open=True, hi_open=True,
                       fix="give the share of each healthy recording kept as history, e.g. "
                           "background_fraction=0.5"), OPTIONAL: True})
    # the severity factor's range [low, high], drawn log-uniformly per simulation: the
    # contribution is scaled by it before it is added to the real window
    background_severity: List[float] = field(default_factory=lambda: [0.5, 2.0], metadata={
        "range": Range(0.0, 1e6, lo_open=True,
                       fix="give background_severity=[low,high] with 0 < low <= high"),
        OPTIONAL: True})


@dataclass
class ImportConfig:
    """``brsbench-import``: real recordings as a dataset in the schema of a generated one.

    ``source``: ``cwru`` (the CWRU files under ``src_dir``, labelled by the package's table,
    ``brsbench.datasets.cwru``; ``cwru_sensor`` picks the accelerometer) or ``files``
    (anyone's recordings, listed in the CSV ``table``: one row per recording with ``path``,
    ``variable`` (a .mat or .npz key, a .csv or .parquet column), ``sample_rate_hz``, ``rpm``,
    ``bearing``, ``condition`` (healthy, ball, inner_race, outer_race, or unknown with an
    empty ``defect_mm``: a recording no task scores, which ``brsbench-predict`` classifies),
    ``defect_mm`` and optionally ``scale`` (to m/s^2, e.g. 9.80665 for g), ``recording`` (an
    integer id) and ``load_hp``). A relative ``path`` is taken under ``src_dir`` when it is given, else under
    the table's own folder; ``src_dir`` is required for ``cwru`` only. Each recording is
    resampled to ``sample_rate_hz`` through the simulator's anti-aliasing path, cut into
    ``window``-sample windows, and stored under the channel ``channel``.
    """

    source: str = _choice("cwru", ("cwru", "the CWRU files under src_dir, by the package's table"),
                          ("files", "the recordings listed in table="))
    src_dir: Optional[str] = None  # cwru: the CWRU folder; files: the base of relative paths
    table: Optional[str] = None
    out_dir: str = "???"
    name: Optional[str] = None  # default: the source's name
    overwrite: bool = False
    sample_rate_hz: float = _num(12000.0, 100.0, 1e7, unit="Hz",
                                 fix="the rate to store the windows at, e.g. 12000")
    window: int = _like(GenerateConfig, "window")
    channel: str = "acc_yh4"  # the housing channel the sensor's signal stands for
    # cwru: the accelerometer (README "Real recordings"); not ``sensor``, which Hydra reads as
    # the simulator's config group. Its default recordings: DE the 44 drive-end files and 97;
    # FE the fan-end ball files 282-293 and 97 (channel=acc_yh2); near every file at the end
    # of its defect and 97 at both (its fan-end reading as recording 10097); BA those of DE
    # that hold a base accelerometer
    cwru_sensor: str = _choice("DE", ("DE", "the drive-end accelerometer (drive-end defects)"),
                               ("FE", "the fan-end accelerometer (fan-end defects)"),
                               ("near", "each file at the accelerometer of its defect's end"),
                               ("BA", "the base"))
    recordings: List[int] = field(default_factory=list)  # cwru: file numbers; [] = the sensor's
    shard_count: int = _int(1, 1, 10**4)
    progress: bool = True


@dataclass
class BenchConfig:
    """``brsbench-bench``: train and evaluate one model on one task and split, with one seed.

    ``model``: ``{name, estimator}`` where ``estimator`` has a ``_target_`` (``conf/model/``);
    ``task.name``: ``detect``, ``size`` or ``diagnose`` (``conf/task/``); ``split``: ``{name,
    ...}`` with the keyword arguments of ``brsbench.datasets.splits.make_split``
    (``conf/split/``; ``sim2real`` adds ``test_dir``, the real dataset it tests on).
    """

    data_dir: str = "???"
    results_dir: str = "results"
    seed: int = _int(0, 0, 2**63 - 1, **_SEED)
    model: Any = None
    task: Any = None
    split: Any = None
    normalize: str = _choice("none", ("none", "the windows as recorded"),
                             ("recording", "each window by the RMS of its recording"))
    save_model: bool = False  # keep the fitted model beside its results (brsbench-predict)
    # the split's own seed: every model and seed is tested on the same simulations
    split_seed: int = _int(0, 0, 2**63 - 1, **_SEED)
    n_threads: Optional[int] = _int(None, 1, 4096, fix="torch's thread count (results depend "
                                                       "on it); null: torch's default")
    # features computed once per dataset content and feature stage, reused across models,
    # seeds, splits and processes; null: <results_dir>/_feature_cache, "off": not on disk
    feature_cache: Optional[str] = None
    # train on a random subset of this many training windows (a model too slow for them all)
    max_train_windows: Optional[int] = _int(None, 2, 10**9, fix="null trains on every window")
    # check each epoch against a random subset of this many validation windows (torch models)
    max_val_windows: Optional[int] = _int(None, 2, 10**9, fix="null validates on every window")


@dataclass
class PredictConfig:
    """``brsbench-predict``: a saved model (``brsbench-bench ... save_model=true``) applied to
    every window of ``data_dir``. ``model``: the results JSON or its ``.model`` folder;
    ``out_dir``: where ``predictions.parquet`` and ``summary.json`` go; ``adabn``:
    re-estimate a torch model's batch-norm statistics on these windows first; ``module``: the
    network of a torch model trained on a module of your own, by its import path
    (``mypkg.nets:TinyNet``): a model folder may name only brsbench's networks by itself, and
    is never the reason a module is imported. ``history_recordings``, ``history_fraction``: the
    machine's healthy history, which sets the model's alarm (``predict_dataset``).
    ``other_target``: apply a model adapted to another import's windows as it was adapted
    (``persist.check_target``)."""

    model: str = "???"
    data_dir: str = "???"
    out_dir: str = "predictions"
    adabn: bool = False
    module: Optional[str] = None
    # recordings of data_dir known healthy: the first history_fraction (null: 0.5) of each sets
    # the model's healthy decision (99 % of them called healthy), as the board's history
    # threshold does; the column predicted_history holds each window's class under it
    history_recordings: Optional[List[int]] = None
    history_fraction: Optional[float] = None
    # a model adapted to one import (CORAL, DANN, ...) applied to another's windows: refused
    # unless this says it is meant (the summary's adapted_to names the import it was aligned to)
    other_target: bool = False


@dataclass
class SpeedGridConfig:
    """``n`` speeds evenly from ``start_rpm`` to ``stop_rpm``, both included."""

    start_rpm: float = _num(1000.0, **_SPEED, fix="e.g. speeds.start_rpm=1000")
    stop_rpm: float = _num(50000.0, **_SPEED, fix="e.g. speeds.stop_rpm=50000")
    n: int = _int(99, 1, 100000, fix="e.g. speeds.n=50 (every 1,000 rpm from 1,000 to 50,000)")


@dataclass
class BifurcationConfig:
    """``brsbench-bifurcation``: Poincare sections over a grid of speeds (the paper's fig. 3).

    Each speed settles for ``settle_s`` seconds or ``settle_revolutions`` revolutions, whichever
    is longer, then the ``channels`` (displacements) are sampled once per revolution, at shaft
    angle 0, for ``revolutions`` revolutions. A speed is period-n (n <= ``max_period``) when
    every point repeats after n revolutions within ``period_atol_m + period_rtol`` times the
    orbit's peak-to-peak; otherwise it is chaotic when its largest Lyapunov exponent, measured
    over ``lyapunov_revolutions`` revolutions from a companion ``lyapunov_d0_m`` away, exceeds
    ``chaos_lyapunov`` per revolution, else quasi-periodic (with ``lyapunov_revolutions=0``
    the 0-1 test decides: chaotic when K > ``chaos_k``). The case is the paper's: a 0.15 mm
    defect on the rear 7009C.
    """

    out_dir: str = "???"
    speeds: SpeedGridConfig = field(default_factory=SpeedGridConfig)
    revolutions: int = _int(400, 2, 10**6, fix="the section needs at least two repeats of the "
                                              "longest period sought; e.g. revolutions=200")
    settle_revolutions: int = _int(100, 0, 10**6, fix="e.g. settle_revolutions=100")
    settle_s: float = _num(0.2, 0.0, 600.0, unit="s", fix="e.g. settle_s=0.2")
    points_per_revolution: int = _int(16, 1, 10000, fix="16 samples per revolution measure "
                                                        "the orbit's size well")
    channels: List[str] = field(default_factory=lambda: ["disp_x4", "disp_y4"])
    defect_mm: float = _num(0.15, 0.0, 200.0, unit="mm", fix="0 means healthy")
    clearance_um: float = _num(1.0, **_CLEARANCE)
    seed: int = _int(0, 0, 2**63 - 1, **_SEED)
    max_period: int = _int(8, 1, 64)
    period_rtol: float = _num(1.0e-3, 0.0, 1.0)
    period_atol_m: float = _num(1.0e-11, 0.0, 1e-3, unit="m")
    lyapunov_revolutions: int = _int(100, 0, 10**6, fix="e.g. lyapunov_revolutions=100; 0 "
                                                        "decides by the 0-1 test alone")
    lyapunov_d0_m: float = _num(1.0e-9, 0.0, 1e-6, lo_open=True, unit="m",
                                fix="well above the integrator's error and well below the "
                                    "orbit: e.g. 1e-9")
    chaos_lyapunov: float = _num(0.01, 0.0, 10.0)
    chaos_k: float = _num(0.5, 0.0, 1.0)
    batch_size: int = _int(8, 1, 4096, fix="e.g. batch_size=8")
    n_threads: Optional[int] = _int(None, 1, 4096, fix="pass null to use every core")
    progress: bool = True
    rotor: RotorConfig = field(default_factory=RotorConfig)
    integrator: IntegratorConfig = field(default_factory=IntegratorConfig)


@dataclass
class SimulateAppConfig(SimulateConfig):
    """``brsbench-simulate``: a :class:`SimulateConfig` plus where to save the record."""

    out: Optional[str] = None  # .npz path for the signals; None prints the summary only


# --------------------------------------------------------------------------- loading


def _plain(value: Any) -> Any:
    """Dataclasses and OmegaConf nodes as plain containers; tuples as lists, recursively."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return dataclasses.asdict(value)
    if type(value).__module__.startswith("omegaconf"):
        from omegaconf import OmegaConf

        return OmegaConf.to_container(value, resolve=True)
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    if hasattr(value, "items") and not isinstance(value, (str, bytes)):  # any mapping
        return {k: _plain(v) for k, v in value.items()}
    return value


_KINDS = {float: "a number", int: "an integer", bool: "true or false", str: "a string"}


def _expected(cls: type, key: str) -> str:
    """What the schema expects at a dotted key (``sweep.speed_rpm[1]``), in words."""
    import typing

    parent, _, name = key.rpartition(".")
    schema = _schema_at(cls, parent)
    item = "[" in name
    hint = _hints(schema).get(name.split("[")[0])
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is typing.Union:  # Optional[X]
        inner = [a for a in args if a is not type(None)]
        return _KINDS.get(inner[0], "a value") + " or null" if inner else "a value"
    if origin in (list, List):
        what = _KINDS.get(args[0], "value") if args else "value"
        return what if item else f"a list of {what.split(' ', 1)[-1]}s"
    return _KINDS.get(hint, "a value of its declared type")


def _omegaconf_error(cls: type, err: Exception) -> UserError:
    """An OmegaConf error as the project's message: the key, the value, what was expected."""
    from omegaconf.errors import ConfigKeyError

    key = str(getattr(err, "full_key", None) or getattr(err, "key", None) or "config")
    if isinstance(err, ConfigKeyError):
        parent = key.rsplit(".", 1)[0] if "." in key else ""
        schema = _schema_at(cls, parent)
        keys = sorted(f.name for f in dataclasses.fields(schema))
        return UserError(f"{key} is not a key of {schema.__name__}; the keys are {keys} "
                         "(see brsbench.config)")
    return UserError(f"{key} must be {_expected(cls, key)}, got {getattr(err, 'value', None)!r}"
                     f"; see brsbench.config.{cls.__name__} for its type and unit")


def _schema_at(cls: type, dotted: str) -> type:
    """The schema nested at a dotted path (``rotor``); ``cls`` itself for ``""``."""
    for part in [p for p in dotted.split(".") if p]:
        nxt = _hints(cls).get(part.split("[")[0])
        if not dataclasses.is_dataclass(nxt):
            return cls
        cls = nxt
    return cls


def check_ranges(cfg: Any, where: str = "") -> None:
    """Check every ranged field of a schema instance (and of its nested schemas)."""
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        key = f"{where}{f.name}"
        rng = f.metadata.get("range") or f.metadata.get("choice")
        if dataclasses.is_dataclass(value):
            check_ranges(value, key + ".")
        elif isinstance(value, list) and value and dataclasses.is_dataclass(value[0]):
            for i, v in enumerate(value):
                check_ranges(v, f"{key}[{i}].")
        elif rng is not None and value is not None:
            if isinstance(value, list):
                for i, v in enumerate(value):
                    rng.check(f"{key}[{i}]", v)
            else:
                rng.check(key, value)


def load(cls: type, *parts: Any) -> Any:
    """The normalised instance of schema ``cls``: its defaults, updated by each part in turn.

    A part is a mapping, a dataclass or an OmegaConf node; nested schemas merge key by key.
    Every value is converted to its declared type, a key the schema lacks is refused with its
    full name, and every range is checked, so a ValueError names the key, the value and the
    fix. The result is what the rest of the package runs and hashes.
    """
    obj = _load_plain(cls, parts)
    if obj is None:
        obj = _load_omegaconf(cls, parts)
    check_ranges(obj)
    return obj


def _load_omegaconf(cls: type, parts: tuple) -> Any:
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    try:
        conf = _template(cls)  # merge returns a new node: the template is never changed
        for part in parts:
            if part is None:
                continue
            plain = _plain(part)
            if not isinstance(plain, dict):
                raise UserError(f"config must be a mapping of keys to values, got {part!r}; "
                                f"see brsbench.config.{cls.__name__} for the keys")
            conf = OmegaConf.merge(conf, plain)
        # values are converted to their types on merge; "???" (a mandatory key not yet set)
        # stays a string, for the consumer to name with its fix
        values = OmegaConf.to_container(conf, resolve=True, throw_on_missing=False)
    except OmegaConfBaseException as err:
        raise _omegaconf_error(cls, err) from None
    return _build(cls, values)


@functools.lru_cache(maxsize=None)
def _hints(cls: type) -> dict:
    import typing

    return typing.get_type_hints(cls)


def _plain_value(hint: Any, v: Any) -> tuple[bool, Any]:
    """``(True, value)`` when ``v`` (already plain: ``_plain``) is what OmegaConf would make of
    it for a field of type ``hint`` (so no conversion is needed), else ``(False, None)``."""
    import typing

    if hint is Any:
        return True, v
    if typing.get_origin(hint) is typing.Union:  # Optional[X]
        if v is None:
            return True, None
        return _plain_value(next(a for a in typing.get_args(hint) if a is not type(None)), v)
    if typing.get_origin(hint) in (list, List) and isinstance(v, list):
        out = [_plain_value(typing.get_args(hint)[0], x) for x in v]
        return (True, [x for _, x in out]) if all(ok for ok, _ in out) else (False, None)
    if hint is float and isinstance(v, (int, float)) and not isinstance(v, bool):
        return True, float(v)
    if hint is int and isinstance(v, int) and not isinstance(v, bool):
        return True, v
    if hint in (str, bool) and type(v) is hint:
        return True, v
    return False, None


def _load_plain(cls: type, parts: tuple) -> Any:
    """``load`` without OmegaConf where every value is already of its declared type (the
    common case: numbers as numbers): the same result in microseconds, not milliseconds.
    None where any value needs OmegaConf's conversion or error message."""
    values = dataclasses.asdict(_default(cls))
    for part in parts:
        if part is None:
            continue
        plain = _plain(part)
        if not isinstance(plain, dict) or not _merge_plain(cls, values, plain):
            return None
    return _build(cls, values)


def _merge_plain(cls: type, values: dict, update: dict) -> bool:
    hints = _hints(cls)
    for key, v in update.items():
        hint = hints.get(key)
        if hint is None:
            return False
        if dataclasses.is_dataclass(hint):
            if not (isinstance(v, dict) and _merge_plain(hint, values[key], v)):
                return False
            continue
        ok, value = _plain_value(hint, v)
        if not ok:
            return False
        values[key] = value
    return True


@functools.lru_cache(maxsize=None)
def _default(cls: type) -> Any:
    return cls()


@functools.lru_cache(maxsize=None)
def _template(cls: type) -> Any:
    """The OmegaConf node of a schema, made once (3.6 ms; a merge onto it costs 1.1 ms)."""
    from omegaconf import OmegaConf

    return OmegaConf.structured(cls)


def _build(cls: type, values: dict) -> Any:
    import typing

    hints = _hints(cls)
    out = {}
    for k, v in values.items():
        hint = hints[k]
        args = typing.get_args(hint)
        if dataclasses.is_dataclass(hint):
            v = _build(hint, v)
        elif args and dataclasses.is_dataclass(args[0]) and isinstance(v, list):
            v = [_build(args[0], x) for x in v]  # List[schema]
        out[k] = v
    return cls(**out)


def register_configs() -> None:
    """Register the schemas with Hydra's ConfigStore (``base_simulate``,
    ``rotor/base_rotor``...)."""
    from hydra.core.config_store import ConfigStore

    cs = ConfigStore.instance()
    cs.store(name="base_simulate", node=SimulateConfig)
    cs.store(name="base_simulate_app", node=SimulateAppConfig)
    cs.store(name="base_generate", node=GenerateConfig)
    cs.store(name="base_bench", node=BenchConfig)
    cs.store(name="base_bifurcation", node=BifurcationConfig)
    cs.store(name="base_import", node=ImportConfig)
    cs.store(name="base_predict", node=PredictConfig)
    cs.store(group="sweep", name="base_sweep", node=SweepConfig)
    cs.store(group="noise", name="base_noise", node=NoiseConfig)
    cs.store(group="rotor", name="base_rotor", node=RotorConfig)
    cs.store(group="integrator", name="base_integrator", node=IntegratorConfig)
    cs.store(group="bearing", name="base_bearing", node=BearingConfig)
    cs.store(group="sensor", name="base_sensor", node=SensorConfig)
    cs.store(group="defect_model", name="base_defect_model", node=DefectModelConfig)
    cs.store(group="measurement", name="base_measurement", node=MeasurementConfig)
