"""Config schemas: the dataclasses that every YAML file under ``conf/`` is checked against.

Each dataclass mirrors a function signature of the package, and is registered with Hydra's
ConfigStore as ``base_<name>`` so that a YAML file can name it in its defaults list and get type
checking for free. Units live in field names wherever a number crosses a boundary (``_mm``,
``_um``, ``_rpm``, ``_s``, ``_hz``); fields without a unit suffix are SI.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import typing
from dataclasses import dataclass, field
from typing import Any, Mapping, Optional


@dataclass
class BearingConfig:
    """An angular-contact (or deep-groove) ball bearing; one YAML file of ``conf/bearing/``.

    The pitch diameter is ``pitch_mm`` when given, else the mean of the two raceway diameters
    (the paper's table 1 gives raceways, not the pitch).
    """

    name: str = "???"
    ball_mm: float = math.nan
    n_balls: int = 0
    contact_angle_deg: float = 0.0
    inner_raceway_mm: Optional[float] = None
    outer_raceway_mm: Optional[float] = None
    pitch_mm: Optional[float] = None
    bore_mm: Optional[float] = None
    outer_mm: Optional[float] = None
    f_i: float = 0.52  # inner groove radius / ball diameter
    f_o: float = 0.53  # outer groove radius / ball diameter
    youngs_modulus_pa: float = 2.08e11
    poisson: float = 0.3


@dataclass
class RotorConfig:
    """The five-mass rotor of MODEL.md section 2 and the choice of bearings.

    ``front_bearing``/``rear_bearing`` are names of files in ``conf/bearing/`` (``7012C``), paths
    to such a YAML file, or a mapping with the fields of :class:`BearingConfig`.
    ``series`` picks how the inner and outer Hertz contacts combine: ``harris`` (the consistent
    form, default) or ``paper_eq3`` (the paper's eq. 3 as printed, about 1.7 times stiffer).
    """

    masses_kg: list = field(default_factory=lambda: [1.5, 2.0, 4.0, 1.5, 1.0])
    k12: float = 1.0e8  # shaft stiffness between nodes 1-2, N/m
    k23: float = 1.0e8
    k34: float = 1.0e8
    k45: float = 1.0e8
    c12: float = 600.0  # shaft damping, N s/m
    c23: float = 600.0
    c34: float = 600.0
    c45: float = 600.0
    c_n: float = 500.0  # bearing damping, N s/m
    e_um: float = 5.0  # unbalance eccentricity at nodes 1, 3, 5
    g: float = 9.81  # gravity along -y, m/s^2
    front_bearing: Any = "7012C"  # at node 2
    rear_bearing: Any = "7009C"  # at node 4
    defect_bearing: str = "rear"  # which bearing has the defective ball: front or rear
    series: str = "harris"


@dataclass
class IntegratorConfig:
    """How the equations of motion are integrated.

    ``dopri5``: adaptive Dormand-Prince 5(4) with dense output and steps that land on the
    defect-window edges; error per component below ``atol + rtol |y|`` with ``atol_disp_m`` for
    displacements and ``atol_vel_m_s`` for velocities. ``rk4``: classical fixed-step Runge-Kutta,
    ``substeps`` steps per internal sample interval (also split at defect-window edges), the
    reference mode.
    """

    method: str = "dopri5"
    rtol: float = 1.0e-8
    atol_disp_m: float = 1.0e-12
    atol_vel_m_s: float = 1.0e-9
    substeps: int = 2
    max_steps: int = 100_000_000


@dataclass
class SimulateConfig:
    """One simulated case and how it is recorded: the arguments of ``brsbench.generator.simulate``.

    Defaults are the project's default case: 4000 rpm, a 0.3 mm ball defect on the rear bearing,
    1 um radial clearance, no noise, accelerations x and y at node 4, 1 s at 25,600 Hz after
    0.2 s of settling, recorded internally at ``oversample`` times the output rate and decimated
    through a linear-phase anti-aliasing filter.
    """

    speed_rpm: float = 4000.0
    defect_mm: float = 0.3
    clearance_um: float = 1.0
    snr_db: float = math.inf
    seed: int = 0
    slip_pct: float = 0.0  # cage and balls run this much slower than pure rolling (0 = none)
    duration_s: float = 1.0
    settle_s: float = 0.2
    sample_rate_hz: float = 25600.0
    oversample: int = 4
    channels: list = field(default_factory=lambda: ["acc_x4", "acc_y4"])
    rotor: RotorConfig = field(default_factory=RotorConfig)
    integrator: IntegratorConfig = field(default_factory=IntegratorConfig)


@dataclass
class SweepConfig:
    """The simulations of a dataset: axes crossed as a grid, some of them drawn within ranges.

    ``speed_rpm``, ``defect_mm`` and ``clearance_um`` are lists of values, crossed as a grid.
    An axis named in ``drawn`` is a range instead, its list ``[low, high]``: the drawn axes are
    sampled together, ``n_draws`` points by ``draw`` (``random``: independent uniform draws;
    ``lhs``: a Latin hypercube), and crossed with the grid axes. Every point is simulated
    ``replicates`` times with fresh random phases. ``snr_db`` is applied at write time: each
    clean simulation is written once per SNR, without being simulated again. ``defect_mm`` 0
    means healthy.
    """

    speed_rpm: list = field(default_factory=lambda: [4000.0])
    defect_mm: list = field(default_factory=lambda: [0.0, 0.15, 0.3, 0.6])
    clearance_um: list = field(default_factory=lambda: [1.0])
    snr_db: list = field(default_factory=lambda: [math.inf])
    drawn: list = field(default_factory=list)
    draw: str = "lhs"
    n_draws: int = 0
    replicates: int = 1


@dataclass
class NoiseConfig:
    """Optional realism, off by default and labelled in every row when on.

    ``speed_fluctuation_pct``: each simulation runs at its nominal speed times ``1 + d``, with
    ``d`` uniform in +-pct/100 (rows keep the nominal ``speed_rpm``; ``speed_actual_rpm`` holds
    the truth). ``slip_pct``: each simulation's cage and balls run slower than pure rolling by a
    slip drawn uniformly in [0, pct] percent (column ``slip_pct``). Measurement noise itself is
    the sweep's ``snr_db`` axis.
    """

    speed_fluctuation_pct: float = 0.0
    slip_pct: float = 0.0


@dataclass
class ShardConfig:
    """``index``: the one shard this job writes (None: every shard, in this process)."""

    index: Optional[int] = None
    count: int = 4


@dataclass
class GenerateConfig:
    """``brsbench-generate``: a dataset of labelled windows in Parquet shards under ``out_dir``.

    The recording keys (``duration_s`` ... ``channels``) are those of :class:`SimulateConfig`;
    ``window`` cuts each record into non-overlapping windows of that many samples.
    """

    name: str = "custom"
    out_dir: str = "???"
    overwrite: bool = False
    seed: int = 0
    window: int = 2048
    duration_s: float = 1.0
    settle_s: float = 0.2
    sample_rate_hz: float = 25600.0
    oversample: int = 4
    channels: list = field(default_factory=lambda: ["acc_x4", "acc_y4"])
    batch_size: int = 8
    n_threads: Optional[int] = None
    progress: bool = True
    stats: bool = True  # stats.json and the card's statistics, when the dataset completes
    shard: ShardConfig = field(default_factory=ShardConfig)
    sweep: SweepConfig = field(default_factory=SweepConfig)
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    rotor: RotorConfig = field(default_factory=RotorConfig)
    integrator: IntegratorConfig = field(default_factory=IntegratorConfig)


@dataclass
class BenchConfig:
    """``brsbench-bench``: train and evaluate one model on one task and split, with one seed.

    ``model``: ``{name, estimator}`` where ``estimator`` has a ``_target_`` (``conf/model/``);
    ``task.name``: ``detect`` or ``size``; ``split``: ``{name, ...}`` with the keyword
    arguments of ``brsbench.datasets.splits.make_split`` (``conf/split/``).
    """

    data_dir: str = "???"
    results_dir: str = "results"
    seed: int = 0
    model: Any = None
    task: Any = None
    split: Any = None


@dataclass
class SpeedGridConfig:
    """``n`` speeds evenly from ``start_rpm`` to ``stop_rpm``, both included."""

    start_rpm: float = 1000.0
    stop_rpm: float = 50000.0
    n: int = 99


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
    revolutions: int = 400
    settle_revolutions: int = 100
    settle_s: float = 0.2
    points_per_revolution: int = 16
    channels: list = field(default_factory=lambda: ["disp_x4", "disp_y4"])
    defect_mm: float = 0.15
    clearance_um: float = 1.0
    seed: int = 0
    max_period: int = 8
    period_rtol: float = 1.0e-3
    period_atol_m: float = 1.0e-11
    lyapunov_revolutions: int = 100
    lyapunov_d0_m: float = 1.0e-9
    chaos_lyapunov: float = 0.01
    chaos_k: float = 0.5
    batch_size: int = 8
    n_threads: Optional[int] = None
    progress: bool = True
    rotor: RotorConfig = field(default_factory=RotorConfig)
    integrator: IntegratorConfig = field(default_factory=IntegratorConfig)


@dataclass
class SimulateAppConfig(SimulateConfig):
    """``brsbench-simulate``: a :class:`SimulateConfig` plus where to save the record."""

    out: Optional[str] = None  # .npz path for the signals; None prints the summary only


def _plain(value: Any) -> Any:
    """Dataclasses and OmegaConf nodes as plain dicts and lists; tuples as lists."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return dataclasses.asdict(value)
    if type(value).__module__.startswith("omegaconf"):
        from omegaconf import OmegaConf

        return OmegaConf.to_container(value, resolve=True)
    if isinstance(value, tuple):
        return list(value)
    return value


@functools.lru_cache(maxsize=None)
def _nested(cls: type) -> dict[str, type]:
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls)
            if dataclasses.is_dataclass(hints[f.name])}


def _merge_dict(cls: type, base: dict, update: Any, where: str) -> dict:
    update = _plain(update)
    if not isinstance(update, Mapping):
        raise ValueError(f"{where.rstrip('.') or 'config'} must be a mapping of keys to values, "
                         f"got {update!r}; see brsbench.config.{cls.__name__} for the keys")
    nested = _nested(cls)
    out = dict(base)
    for key, value in update.items():
        if key not in base:
            raise ValueError(
                f"{where}{key} is not a key of {cls.__name__}, got it with value {value!r}; "
                f"the keys are {sorted(base)} (see brsbench.config)")
        if key in nested:
            out[key] = _merge_dict(nested[key], base[key], value, f"{where}{key}.")
        else:
            out[key] = _plain(value)
    return out


def _build(cls: type, values: dict) -> Any:
    nested = _nested(cls)
    return cls(**{k: _build(nested[k], v) if k in nested else v for k, v in values.items()})


def merge(cls: type, *parts: Any) -> Any:
    """An instance of the schema ``cls`` from its defaults updated by each part in turn.

    A part is a mapping, a dataclass or an OmegaConf node; nested schemas merge key by key and
    a key the schema lacks is refused with its full name (a misspelt key is never ignored).
    Values are not converted: the consumers validate them with messages of their own.
    """
    values = dataclasses.asdict(cls())
    for part in parts:
        if part is not None:
            values = _merge_dict(cls, values, part, "")
    return _build(cls, values)


def register_configs() -> None:
    """Register the schemas with Hydra's ConfigStore (``base_simulate``, ``rotor/base_rotor``...)."""
    from hydra.core.config_store import ConfigStore

    cs = ConfigStore.instance()
    cs.store(name="base_simulate", node=SimulateConfig)
    cs.store(name="base_simulate_app", node=SimulateAppConfig)
    cs.store(name="base_generate", node=GenerateConfig)
    cs.store(name="base_bench", node=BenchConfig)
    cs.store(name="base_bifurcation", node=BifurcationConfig)
    cs.store(group="sweep", name="base_sweep", node=SweepConfig)
    cs.store(group="noise", name="base_noise", node=NoiseConfig)
    cs.store(group="rotor", name="base_rotor", node=RotorConfig)
    cs.store(group="integrator", name="base_integrator", node=IntegratorConfig)
    cs.store(group="bearing", name="base_bearing", node=BearingConfig)
