"""Config schemas: the dataclasses that every YAML file under ``conf/`` is checked against.

Each dataclass mirrors a function signature of the package, and is registered with Hydra's
ConfigStore as ``base_<name>`` so that a YAML file can name it in its defaults list and get type
checking for free. Units live in field names wherever a number crosses a boundary (``_mm``,
``_um``, ``_rpm``, ``_s``, ``_hz``); fields without a unit suffix are SI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Optional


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
    duration_s: float = 1.0
    settle_s: float = 0.2
    sample_rate_hz: float = 25600.0
    oversample: int = 4
    channels: list = field(default_factory=lambda: ["acc_x4", "acc_y4"])
    rotor: RotorConfig = field(default_factory=RotorConfig)
    integrator: IntegratorConfig = field(default_factory=IntegratorConfig)


@dataclass
class SimulateAppConfig(SimulateConfig):
    """``brsbench-simulate``: a :class:`SimulateConfig` plus where to save the record."""

    out: Optional[str] = None  # .npz path for the signals; None prints the summary only


def register_configs() -> None:
    """Register the schemas with Hydra's ConfigStore (``base_simulate``, ``rotor/base_rotor``...)."""
    from hydra.core.config_store import ConfigStore

    cs = ConfigStore.instance()
    cs.store(name="base_simulate", node=SimulateConfig)
    cs.store(name="base_simulate_app", node=SimulateAppConfig)
    cs.store(group="rotor", name="base_rotor", node=RotorConfig)
    cs.store(group="integrator", name="base_integrator", node=IntegratorConfig)
    cs.store(group="bearing", name="base_bearing", node=BearingConfig)
