"""Bearings: geometry, Hertz contact stiffness and characteristic frequencies (docs/model.md
sections 3-4).

Bearings are data: one YAML file each in ``conf/bearing/`` (``7009C``, ``7012C``, ``6205``), read
into a :class:`Bearing`. A user adds a bearing with a new file, a path to one, or a mapping.
Lengths are in mm at this boundary (as in the catalogues) and SI in every derived quantity.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import yaml
from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

from brsbench.config import BearingConfig, load
from brsbench.errors import UserError, invalid

#: Ways of combining the inner and outer contact into one ball stiffness k_n (docs/model.md,
#: section 4).
SERIES = ("harris", "paper_eq3")


@dataclass(frozen=True)
class Bearing:
    """A ball bearing with its outer ring fixed. Lengths in mm, as in ``conf/bearing/*.yaml``."""

    name: str
    ball_mm: float
    n_balls: int
    contact_angle_deg: float
    pitch_mm: float
    inner_raceway_mm: float | None = None
    outer_raceway_mm: float | None = None
    bore_mm: float | None = None
    outer_mm: float | None = None
    f_i: float = 0.52
    f_o: float = 0.53
    youngs_modulus_pa: float = 2.08e11
    poisson: float = 0.3

    @property
    def gamma(self) -> float:
        """``Dw cos(alpha) / Dm``, dimensionless."""
        return self.ball_mm * math.cos(math.radians(self.contact_angle_deg)) / self.pitch_mm

    @property
    def ball_m(self) -> float:
        return self.ball_mm * 1e-3


def _validate_bearing(b: Bearing, where: str) -> None:
    """What depends on several fields (each field's own range is the schema's)."""
    fix = "fix the bearing's YAML file (lengths in millimetres, angles in degrees)"
    if not b.ball_mm < b.pitch_mm:
        raise invalid(f"{where}.ball_mm", b.ball_mm,
                      f"smaller than the pitch diameter {b.pitch_mm:g} mm", fix)
    if b.n_balls * b.ball_mm >= math.pi * b.pitch_mm:
        raise invalid(f"{where}.n_balls", b.n_balls,
                      f"few enough to fit: {b.n_balls} balls of {b.ball_mm:g} mm overlap on a "
                      f"{b.pitch_mm:g} mm pitch circle", fix)


def bearing_from_mapping(spec: Mapping[str, Any], where: str = "bearing") -> Bearing:
    """Build a :class:`Bearing` from a mapping with the fields of ``BearingConfig``, typed and
    range-checked by that schema (``brsbench.config.load``)."""
    spec = {k: v for k, v in dict(spec).items() if k != "defaults"}
    for key in ("name", "ball_mm", "n_balls"):
        if key not in spec or spec[key] in (None, "???"):
            raise UserError(f"{where}.{key} is missing; every bearing needs name, ball_mm, "
                            "n_balls and either pitch_mm or both raceway diameters")
    spec["name"] = str(spec["name"])  # a numeric name (6205) parsed as a number by YAML
    try:
        cfg = load(BearingConfig, spec)
    except ValueError as err:
        raise UserError(f"{where}.{err}") from None
    pitch = cfg.pitch_mm
    if pitch is None:
        if cfg.inner_raceway_mm is None or cfg.outer_raceway_mm is None:
            raise UserError(
                f"{where}.pitch_mm is missing and cannot be derived: give pitch_mm, or both "
                "inner_raceway_mm and outer_raceway_mm (their mean is the pitch diameter)")
        pitch = 0.5 * (cfg.inner_raceway_mm + cfg.outer_raceway_mm)
    b = Bearing(**{**asdict(cfg), "pitch_mm": float(pitch)})
    _validate_bearing(b, where)
    return b


def bearing_names() -> list[str]:
    """Names of the bearings shipped in ``conf/bearing/``."""
    root = resources.files("brsbench.conf") / "bearing"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".yaml")
                  and not p.name.startswith("base_"))


@lru_cache(maxsize=None)
def _load_named(name: str) -> Bearing:
    path = resources.files("brsbench.conf") / "bearing" / f"{name}.yaml"
    return bearing_from_mapping(_read_yaml(path), where=f"conf/bearing/{name}.yaml")


def _read_yaml(path) -> dict:
    data = yaml.safe_load(path.read_text())
    data = {k: v for k, v in data.items() if k != "defaults"}
    return data


def get_bearing(spec: Any, where: str = "bearing") -> Bearing:
    """Resolve a bearing from a name in ``conf/bearing/``, a YAML path, a mapping or a Bearing."""
    if isinstance(spec, Bearing):
        return spec
    if isinstance(spec, BearingConfig):
        return bearing_from_mapping(asdict(spec), where)
    if isinstance(spec, Mapping) or hasattr(spec, "items"):
        return bearing_from_mapping({k: v for k, v in spec.items()}, where)
    if isinstance(spec, int) and not isinstance(spec, bool):
        spec = str(spec)  # a numeric name such as 6205, parsed as a number by YAML or Hydra
    if isinstance(spec, (str, Path)):
        s = str(spec)
        if s.endswith((".yaml", ".yml")):
            p = Path(s)
            if not p.is_file():
                raise UserError(f"{where} = {s!r} is not an existing bearing file; pass the "
                                "path of a YAML file with the fields of BearingConfig, or the "
                                f"name of a shipped bearing ({bearing_names()})")
            return bearing_from_mapping(_read_yaml(p), where=s)
        if not (resources.files("brsbench.conf") / "bearing" / f"{s}.yaml").is_file():
            raise UserError(
                f"{where} = {s!r} is not a known bearing; shipped bearings are "
                f"{bearing_names()}. Add one as a YAML file in conf/bearing/, or pass a path "
                "to such a file or a mapping of its fields")
        return _load_named(s)
    raise UserError(
        f"{where} must be a bearing name (one of {bearing_names()}), a YAML path or a "
        f"mapping, got {spec!r}")


# --------------------------------------------------------------------------- kinematics


def characteristic_frequencies(bearing: Any, speed_rpm: float) -> dict[str, float]:
    """Characteristic frequencies in Hz with the outer ring fixed (docs/model.md section 3).

    Returns ``fs`` (shaft), ``fc`` (cage, FTF), ``bsf`` (ball spin relative to the cage),
    ``fb`` (ball defect, ``2 bsf``: the defect meets both races once per spin), ``bpfo`` and
    ``bpfi``.
    """
    b = get_bearing(bearing)
    speed = float(speed_rpm)
    if not (math.isfinite(speed) and speed > 0):
        raise UserError(f"speed_rpm must be a finite number > 0, got {speed_rpm!r}")
    fs = speed / 60.0
    g = b.gamma
    fc = 0.5 * fs * (1.0 - g)
    bsf = fs * b.pitch_mm / (2.0 * b.ball_mm) * (1.0 - g * g)
    return {"fs": fs, "fc": fc, "bsf": bsf, "fb": 2.0 * bsf,
            "bpfo": b.n_balls * fc, "bpfi": b.n_balls * (fs - fc)}


# --------------------------------------------------------------------------- Hertz contact


def _curvature_difference(kappa: float) -> float:
    m = 1.0 - 1.0 / (kappa * kappa)
    e, k = ellipe(m), ellipk(m)
    return ((kappa * kappa + 1.0) * e - 2.0 * k) / ((kappa * kappa - 1.0) * e)


def _ellipticity(curv_diff: float) -> float:
    """The contact ellipse's ratio of axes kappa = a / b from the curvature difference F."""
    if curv_diff <= 0:
        return 1.0  # equal principal curvatures: a circle
    return brentq(lambda k: _curvature_difference(k) - curv_diff, 1.0 + 1e-12, 1e4,
                  xtol=1e-14, rtol=1e-14, maxiter=500)


def _delta_star(curv_diff: float) -> float:
    """Dimensionless deformation delta* from the curvature difference F (exact route)."""
    if curv_diff <= 0:
        return 1.0  # point contact of equal principal curvatures: a circle, delta* = 1
    kappa = _ellipticity(curv_diff)
    m = 1.0 - 1.0 / (kappa * kappa)
    return (2.0 * ellipk(m) / math.pi) * (math.pi / (2.0 * kappa * kappa * ellipe(m))) ** (1.0 / 3.0)


def _b_star(curv_diff: float) -> float:
    """Dimensionless semi-minor axis b* = (2 E(m) / (pi kappa))^(1/3) (1 for a circle)."""
    kappa = _ellipticity(curv_diff)
    m = 1.0 - 1.0 / (kappa * kappa)
    return (2.0 * ellipe(m) / (math.pi * kappa)) ** (1.0 / 3.0)


def contact_curvatures(bearing: Any, race: str) -> tuple[float, float, float, float]:
    """``(rho_11, rho_12, rho_21, rho_22)`` in 1/m for the ball against ``race`` (inner/outer)."""
    b = get_bearing(bearing)
    dw, g = b.ball_m, b.gamma
    if race == "inner":
        return 2 / dw, 2 / dw, (2 / dw) * g / (1 - g), -1 / (b.f_i * dw)
    if race == "outer":
        return 2 / dw, 2 / dw, -(2 / dw) * g / (1 + g), -1 / (b.f_o * dw)
    raise UserError(f"race must be 'inner' or 'outer', got {race!r}")


def hertz_coefficient(bearing: Any, race: str) -> float:
    """Hertz point-contact coefficient ``k`` in N/m^1.5 (``Q = k delta^1.5``), paper eq. 4."""
    b = get_bearing(bearing)
    r11, r12, r21, r22 = contact_curvatures(b, race)
    sum_rho = r11 + r12 + r21 + r22
    curv_diff = ((r11 - r12) + (r21 - r22)) / sum_rho
    ds = _delta_star(curv_diff)
    compliance = 2.0 * (1.0 - b.poisson ** 2) / b.youngs_modulus_pa  # ball and race: same steel
    return (2 ** 2.5 / 3.0) * sum_rho ** -0.5 / compliance * ds ** -1.5


def contact_half_width(bearing: Any, race: str, load_n: float) -> float:
    """Semi-minor axis ``b`` (m) of the Hertz contact ellipse of a ball pressed on ``race``
    (inner/outer) with ``load_n``: its half-width along the rolling direction (the major axis
    lies across the groove). ``b = b* (3 Q (1 - nu^2) 2 / (2 sum rho E))^(1/3)``,
    ``b* = (2 E(m) / (pi kappa))^(1/3)`` (docs/model.md section 14)."""
    b = get_bearing(bearing)
    r11, r12, r21, r22 = contact_curvatures(b, race)
    sum_rho = r11 + r12 + r21 + r22
    curv_diff = ((r11 - r12) + (r21 - r22)) / sum_rho
    compliance = 2.0 * (1.0 - b.poisson ** 2) / b.youngs_modulus_pa
    return _b_star(curv_diff) * (3.0 * float(load_n) * compliance / (2.0 * sum_rho)) ** (1 / 3)


def half_width_per_root_approach(bearing: Any, race: str, series: str = "harris") -> float:
    """``c`` in ``b = c sqrt(delta)``: the half-width of section 14 at the load
    ``Q = k_n delta^1.5`` of a ball whose approach between the races is ``delta`` (m)."""
    kn = ball_stiffness(bearing, series)
    return contact_half_width(bearing, race, kn)  # Q^(1/3) = kn^(1/3) delta^(1/2)


def raceway_radius_m(bearing: Any, race: str) -> float:
    """Radius (m) of a raceway at the contact: ``Dm (1 -+ gamma) / 2`` (inner, outer)."""
    b = get_bearing(bearing)
    sign = -1.0 if race == "inner" else 1.0
    return 0.5e-3 * b.pitch_mm * (1.0 + sign * b.gamma)


def ball_stiffness(bearing: Any, series: str = "harris") -> float:
    """Load-deflection constant ``k_n`` of one ball between both races, N/m^1.5.

    ``harris``: ``(k_i^(-2/3) + k_o^(-2/3))^(-3/2)``, the consistent series combination, since a
    contact deforms by ``(Q/k)^(2/3)``. ``paper_eq3``: ``1 / (k_i^(-3/2) + k_o^(-3/2))^(2/3)``,
    the paper's eq. 3 as printed (exponents swapped), about 1.7 times stiffer.
    """
    ki, ko = hertz_coefficient(bearing, "inner"), hertz_coefficient(bearing, "outer")
    if series == "harris":
        return (ki ** (-2 / 3) + ko ** (-2 / 3)) ** -1.5
    if series == "paper_eq3":
        return 1.0 / (ki ** -1.5 + ko ** -1.5) ** (2 / 3)
    raise UserError(f"rotor.series must be one of {SERIES}, got {series!r}; "
                    "use harris (default) or paper_eq3 (the paper's eq. 3 as printed)")


def defect_span(bearing: Any, defect_mm: float) -> float:
    """Angle ``theta_R = 2 asin(L / Dw)`` (rad) that a defect of width L spans on the ball."""
    b = get_bearing(bearing)
    return 2.0 * math.asin(float(defect_mm) / b.ball_mm)


def defect_depth_m(bearing: Any, defect_mm: float) -> float:
    """Peak displacement excitation ``Dw/2 (1 - cos(theta_R / 2))`` in m (docs/model.md,
    section 5)."""
    b = get_bearing(bearing)
    return 0.5 * b.ball_m * (1.0 - math.cos(0.5 * defect_span(b, defect_mm)))
