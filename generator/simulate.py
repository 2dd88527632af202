"""The simulator's driver: validate -> pack arrays -> kernels -> channels, decimation, noise.

``simulate`` runs one case, ``simulate_batch`` many in parallel over cores. Every input is
checked here, in Python, with an error that names the key, the value and the fix; the numba
kernels in ``_kernels.py`` only compute. Random draws (cage and defect start angles, noise) come
from ``np.random.SeedSequence(seed)`` of each case, so a case's output does not depend on the
thread count, the batch size or its place in the batch.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
from scipy.signal import firwin

from brsbench.config import (BATCH_WIDE, MAX_SENSOR_MODES, IntegratorConfig, Range,
                             RecordingConfig, RotorConfig, SimulateConfig, load)
from brsbench.errors import SimulationError, UserError, invalid

from . import _kernels as K
from .geometry import (Bearing, ball_stiffness, characteristic_frequencies, defect_span,
                       get_bearing, half_width_per_root_approach, raceway_radius_m)
from .measurement import apply_chain, seed_stream, structure_path

CHANNEL_RE = re.compile(r"^(disp|vel|acc)_([xy])(h?)([1-5])$")
_KINDS = {"disp": K.CH_DISP, "vel": K.CH_VEL, "acc": K.CH_ACC}
_METHODS = {"dopri5": 0.0, "rk4": 1.0}
#: What each kernel status code means, in words.
STATUS_MESSAGES = {
    K.STEP_UNDERFLOW: "the step size fell below round-off",
    K.TOO_MANY_STEPS: "integrator.max_steps was reached",
    K.NOT_FINITE: "the state became NaN or infinite",
    K.DIVERGED: f"a displacement exceeded {K.DIVERGE_M * 1e3:g} mm (the rotor left its bearings)",
    K.NO_EQUILIBRIUM: "Newton's method found no static equilibrium under gravity",
}
#: Per-case keys that may differ within a batch (the rest must be shared): the keys
#: SimulateConfig declares itself, and the option groups of SystemConfig not marked
#: BATCH_WIDE. Derived from the schema, so a new key or group is carried without a list to
#: keep (tests/test_keys.py ties them).
CASE_KEYS = tuple(
    f.name for f in dataclasses.fields(SimulateConfig)
    if f.name not in {g.name for g in dataclasses.fields(RecordingConfig)}
    and not f.metadata.get(BATCH_WIDE))
#: Extra samples each side of the record (output samples), for the decimation filter's edges.
_EDGE = 10


@dataclass
class Simulation:
    """A simulated record.

    ``signals``: float32, shape ``(n_channels, n_samples)``, in m, m/s or m/s^2 by channel kind.
    ``params``: the case (speed, defect, clearance, SNR, seed) and its random draws.
    ``config``: the fully resolved :class:`~brsbench.config.SimulateConfig` as a dict.
    """

    signals: np.ndarray
    channels: tuple
    sample_rate_hz: float
    params: dict
    config: dict = field(repr=False)
    stats: dict = field(default_factory=dict, repr=False)

    @property
    def t(self) -> np.ndarray:
        """Sample times in s, from the end of the settling time."""
        return np.arange(self.signals.shape[1]) / self.sample_rate_hz

    def __getitem__(self, channel: str) -> np.ndarray:
        try:
            return self.signals[self.channels.index(channel)]
        except ValueError:
            raise KeyError(f"no channel {channel!r}; this record has {list(self.channels)}") from None

    @property
    def frequencies(self) -> dict:
        """Kinematic (pure-rolling) frequencies (Hz) of the defective bearing at this speed.

        With ``slip_pct`` > 0 the true fc, bsf and fb lie that many percent lower."""
        return dict(self.params["frequencies"])


# --------------------------------------------------------------------------- validation


def channel_dof(name: str, where: str = "channels", flexible: bool = True) -> tuple[int, int]:
    """A channel name -> (kind code, displacement DOF): ``acc_y4`` is the vertical acceleration
    of node 4, ``acc_yh4`` that of the housing of the bearing at node 4 (docs/model.md
    section 10)."""
    m = CHANNEL_RE.match(str(name))
    if not m or (m.group(3) and m.group(4) not in "24"):
        raise UserError(
            f"{where} = {name!r} is not a channel; expected <disp|vel|acc>_<x|y><node 1-5> "
            "(a rotor node) or <disp|vel|acc>_<x|y>h<2|4> (the housing of the bearing at node 2 "
            "or 4), such as 'acc_y4' (acceleration, vertical, node 4) or 'acc_yh4'")
    kind, axis, housing, node = m.groups()
    if housing:
        if not flexible:
            raise UserError(f"{where} = {name!r} is a housing channel, and the housings are "
                            "rigid; set rotor.flexible_housings=true (docs/model.md section "
                            "10) or record a rotor node such as 'acc_y4'")
        b = 0 if node == "2" else 1
        return _KINDS[kind], (10 if axis == "x" else 12) + b
    return _KINDS[kind], (0 if axis == "x" else 5) + int(node) - 1


def parse_channels(channels: Iterable[str], flexible: bool = True, sensor: str | None = None
                   ) -> tuple[tuple[str, ...], np.ndarray]:
    """Channel names (``acc_y4``) -> (names, int64 codes ``(n, 2)``: kind, degree of freedom).

    ``flexible``: whether housing channels exist (``rotor.flexible_housings``); ``sensor``: the
    channel recorded through the sensor path (``sensor.channel``), if any."""
    if isinstance(channels, str):
        channels = [channels]
    names = tuple(channels)
    if not names:
        raise UserError("channels must name at least one channel, got []; e.g. "
                        "channels=['acc_x4', 'acc_y4']")
    codes = np.empty((len(names), 2), dtype=np.int64)
    for i, name in enumerate(names):
        codes[i] = channel_dof(name, f"channels[{i}]", flexible)
        if sensor is not None and name == sensor:
            codes[i, 0] = K.CH_SENSOR
    if len(set(names)) != len(names):
        raise UserError(f"channels must name each channel once, got {list(names)}; drop the "
                        "duplicates")
    return names, codes


@lru_cache(maxsize=256)
def _kn(bearing: Bearing, series: str) -> float:
    return ball_stiffness(bearing, series)


def _validate_rotor(r: RotorConfig) -> tuple[Bearing, Bearing]:
    """What of a rotor its schema cannot check (its string choices are the schema's
    ``Choice``s, checked by ``brsbench.config.load``), and its two bearings."""
    if len(r.masses_kg) != 5:
        raise invalid("rotor.masses_kg", list(r.masses_kg), "a list of 5 masses",
                      "give m1..m5 in kg, e.g. [1.5, 2.0, 4.0, 1.5, 1.0]")
    front = get_bearing(r.front_bearing, "rotor.front_bearing")
    rear = get_bearing(r.rear_bearing, "rotor.rear_bearing")
    return front, rear


def _validate_recording(c: SimulateConfig) -> None:
    if round(c.duration_s * c.sample_rate_hz) < 1:
        raise invalid("duration_s", c.duration_s, f">= one sample (1/{c.sample_rate_hz:g} s)",
                      "lengthen the record")
    parse_channels(c.channels, c.rotor.flexible_housings)


def _validate_options(c: SimulateConfig) -> None:
    """The sensor path, the defect model and the measurement chain (sections 11-13)."""
    sen = c.sensor
    n = len(sen.freq_hz)
    if len(sen.zeta) != n or len(sen.gain) != n:
        raise invalid("sensor.zeta", list(sen.zeta), f"one damping ratio and one gain per mode "
                      f"(sensor.freq_hz has {n}; sensor.gain has {len(sen.gain)})",
                      "give sensor.freq_hz, sensor.zeta and sensor.gain the same length")
    if n > MAX_SENSOR_MODES:
        raise invalid("sensor.freq_hz", list(sen.freq_hz), f"at most {MAX_SENSOR_MODES} modes",
                      "keep the mount's strongest modes")
    if sen.channel is not None:
        kind, _ = channel_dof(sen.channel, "sensor.channel", c.rotor.flexible_housings)
        if kind != K.CH_ACC or sen.channel not in c.channels:
            raise invalid("sensor.channel", sen.channel, "one of the acceleration channels "
                          f"recorded (channels={list(c.channels)})",
                          "name an acc_ channel of `channels`, e.g. the housing's acc_yh4")
    elif n:
        raise invalid("sensor.channel", None, "the channel the mount modes apply to",
                      "set sensor.channel (e.g. acc_yh4), or drop sensor.freq_hz")
    m = c.measurement
    if len(m.tones_rms) != len(m.tones_hz):
        raise invalid("measurement.tones_rms", list(m.tones_rms),
                      f"one level per tone ({len(m.tones_hz)} in measurement.tones_hz)",
                      "give measurement.tones_hz and measurement.tones_rms the same length")
    if m.tones_sidebands and not m.tones_hz:
        raise invalid("measurement.tones_sidebands", m.tones_sidebands,
                      "0 without measurement.tones_hz (the sidebands modulate those tones; "
                      "the shaft and line tones are not modulated)",
                      "list the machine's tones in measurement.tones_hz and tones_rms, or set "
                      "measurement.tones_sidebands=0 (docs/model.md section 13)")
    if m.background_structure_share > 0 and m.background_rms > 0:
        for name in c.channels:
            mt = CHANNEL_RE.match(str(name))
            if mt is None:  # not a channel: refused by name where the channels are read
                continue
            kind, _, housing, _ = mt.groups()
            if kind == "acc" and not housing:  # (a housing's on rigid housings: refused)
                raise invalid("measurement.background_structure_share",
                              m.background_structure_share,
                              f"0 while a rotor node's acceleration is recorded (channel "
                              f"{name}; the structural path is a housing's mode)",
                              "record the housings' channels (acc_xh2, acc_yh2, acc_xh4, "
                              "acc_yh4) with rotor.flexible_housings=true, or set "
                              "measurement.background_structure_share=0 (a dataset: drop its "
                              "randomize entry too; docs/model.md section 13)")
    mod = list(m.background_shaft_modulation)
    if any(mod) and m.background_rms == 0:
        raise invalid("measurement.background_shaft_modulation", mod,
                      "empty (or zeros) without a background (measurement.background_rms=0: "
                      "the modulation acts on the background alone)",
                      "set measurement.background_rms, or measurement."
                      "background_shaft_modulation=[] (docs/model.md section 13)")
    if m.background_high_hz is not None and m.background_high_hz <= m.background_low_hz:
        raise invalid("measurement.background_high_hz", m.background_high_hz,
                      f"above measurement.background_low_hz ({m.background_low_hz:g} Hz)",
                      "give the background band as low < high, or null for Nyquist")


def _validate_case(c: SimulateConfig, defect_brg: Bearing, where: str = "") -> None:
    """What depends on the bearing: the defect must be narrower than the ball, and a race
    pit shorter than half the balls' spacing on its race (one ball in it at a time, with a gap
    between passes: docs/model.md section 14)."""
    Range(0.0, defect_brg.ball_mm, hi_open=True, unit="mm").check(
        f"{where}defect_mm", c.defect_mm,
        fix=f"the defect width must stay below the ball diameter of the {defect_brg.name} "
            f"({defect_brg.ball_mm:g} mm); 0 means healthy")
    if c.defect_location != "ball" and c.defect_mm > 0:
        spacing = 2.0 * math.pi * raceway_radius_m(defect_brg, c.defect_location) \
            / defect_brg.n_balls * 1e3
        if c.defect_mm >= 0.5 * spacing:
            raise invalid(f"{where}defect_mm", c.defect_mm,
                          f"below half the balls' spacing on the {c.defect_location} race of "
                          f"the {defect_brg.name} ({0.5 * spacing:.3g} mm) for a race defect",
                          "narrow the pit: wider, two balls would be in it at once, which the "
                          "model of docs/model.md section 14 does not hold")


# --------------------------------------------------------------------------- packing


def case_draws(seed: int) -> dict[str, float]:
    """The case's random start angles (rad), from the first child of ``SeedSequence(seed)``."""
    a = seed_stream(seed, 0).uniform(0.0, 2.0 * np.pi, size=3)
    return {"theta0_front": float(a[0]), "theta0_rear": float(a[1]), "phi0": float(a[2])}


def wander_terms(seed: int, wander_hz: float) -> np.ndarray:
    """The wander process's components ``(w rad/s, phase rad)``, shape ``(WANDER_TERMS, 2)``:
    frequencies uniform in (0, wander_hz], phases uniform (docs/model.md section 12)."""
    rng = seed_stream(seed, 2)
    f = wander_hz * (1.0 - rng.random(K.WANDER_TERMS))
    phase = rng.uniform(0.0, 2.0 * np.pi, K.WANDER_TERMS)
    return np.stack([2.0 * np.pi * f, phase], axis=1)


def defect_draws(seed: int, corr_m: float, arc_per_a: float) -> dict[str, Any]:
    """The draws of section 14, from child 4 of ``SeedSequence(seed)`` (in a fixed order,
    whatever the options): the inner-race defect's start angle (rad), the pass offsets' hash
    key, and the rough floor's terms ``(wavenumber per unit of the window coordinate a,
    phase)``, shape ``(N_ROUGH, 2)``: wavenumbers of a Gaussian correlation
    ``exp(-(x / corr_m)^2)`` (normal with variance ``2 / corr_m^2`` per m), phases uniform."""
    rng = seed_stream(seed, 4)
    angle = float(rng.uniform(0.0, 2.0 * np.pi))
    key = int(rng.integers(0, 2 ** 52))
    k = np.abs(rng.normal(0.0, math.sqrt(2.0) / corr_m, K.N_ROUGH)) * arc_per_a
    psi = rng.uniform(0.0, 2.0 * np.pi, K.N_ROUGH)
    return {"inner_angle0": angle, "key": key, "terms": np.stack([k, psi], axis=1)}


def ball_sizes(seed: int, n_balls: int, rms_um: float) -> np.ndarray:
    """Each ball's diameter less the set's mean (m), from child 5 of ``SeedSequence(seed)``:
    normal deviations, their mean removed and scaled to an RMS of exactly ``rms_um``
    (docs/model.md section 17)."""
    x = seed_stream(seed, 5).standard_normal(n_balls)
    x -= x.mean()
    return x * (rms_um * 1e-6 / math.sqrt(np.mean(x * x)))


def load_phases(seed: int, n: int) -> np.ndarray:
    """The phases (rad) of the rotor load's swing at the shaft's first ``n`` harmonics, from
    child 8 of ``SeedSequence(seed)`` (docs/model.md section 20)."""
    return seed_stream(seed, 8).uniform(0.0, 2.0 * np.pi, n)


def _pack_defect_location(p: np.ndarray, c: SimulateConfig, defective: Bearing,
                          brg_offset: int) -> None:
    """The race window and the rough profile's constants (docs/model.md section 14)."""
    dm = c.defect_model
    loc = c.defect_location
    if loc == "ball" and dm.profile != "rough":
        return  # the paper's defect (and the edge profile): nothing of section 14
    tr = p[K.P_DEF_TR]
    r = p[K.P_DEF_R]
    if loc == "ball":
        arc_per_a = r  # the window coordinate is the ball's angle: arc r a on its surface
    else:
        p[K.P_DEF_LOC] = K.LOC_OUTER if loc == "outer" else K.LOC_INNER
        length = c.defect_mm * 1e-3
        span = length / raceway_radius_m(defective, loc)  # the pit's arc on its race
        z = defective.n_balls
        p[K.P_DEF_RPER] = 2.0 * math.pi / z
        p[K.P_DEF_RSCALE] = tr / span
        arc_per_a = length / tr
    draws = defect_draws(c.seed, dm.roughness_corr_um * 1e-6, arc_per_a)
    wc = p[brg_offset + K.B_WC]
    th0 = p[brg_offset + K.B_TH0]
    if loc == "outer":
        p[K.P_DEF_RPH0] = th0 - math.radians(dm.outer_angle_deg) + 0.5 * span
        p[K.P_DEF_RRATE] = wc
    elif loc == "inner":
        p[K.P_DEF_RPH0] = draws["inner_angle0"] - th0 + 0.5 * span
        p[K.P_DEF_RRATE] = p[K.P_W] - wc
    if dm.profile != "rough":
        return
    p[K.P_DEF_PROFILE] = K.PROFILE_ROUGH
    for key, race in ((K.P_DEF_BETA_O, "outer"), (K.P_DEF_BETA_I, "inner")):
        # the half-width b = c sqrt(delta) as an extent of the window coordinate a
        p[key] = half_width_per_root_approach(defective, race, c.rotor.series) / arc_per_a
    p[K.P_DEF_SIGMA] = dm.roughness_um * 1e-6 * math.sqrt(2.0 / K.N_ROUGH)
    p[K.P_DEF_ROUGH:K.P_DEF_ROUGH + 2 * K.N_ROUGH] = draws["terms"].ravel()
    # each pass's start offset, uniform in [-J, J]: its RMS J / sqrt(3) is jitter_pct of the
    # pass (a ball defect: pi of phi; a race defect: a ball spacing, 2 pi / Z of the cage, as
    # an extent of the window coordinate a)
    period = math.pi if loc == "ball" else p[K.P_DEF_RPER] * p[K.P_DEF_RSCALE]
    p[K.P_DEF_JIT] = math.sqrt(3.0) * dm.jitter_pct / 100.0 * period
    p[K.P_DEF_KEY] = float(draws["key"])


def pack_params(c: SimulateConfig, front: Bearing, rear: Bearing, draws: Mapping[str, float]
                ) -> np.ndarray:
    """The kernel's float64 parameter vector of one case (layout in ``_kernels.py``)."""
    r = c.rotor
    p = np.zeros(K.N_PARAMS)
    w = 2.0 * np.pi * c.speed_rpm / 60.0
    p[K.P_W] = w
    p[K.P_G] = r.g
    p[K.P_E] = r.e_um * 1e-6
    p[K.P_M:K.P_M + 5] = r.masses_kg
    p[K.P_K:K.P_K + 4] = (r.k12, r.k23, r.k34, r.k45)
    p[K.P_C:K.P_C + 4] = (r.c12, r.c23, r.c34, r.c45)
    p[K.P_CN] = r.c_n
    rolling = 1.0 - c.slip_pct / 100.0  # slip slows the cage and the balls' spin alike
    for b, (brg, th0) in enumerate(((front, draws["theta0_front"]), (rear, draws["theta0_rear"]))):
        o = K.P_BRG + b * K.BLOCK
        f = characteristic_frequencies(brg, c.speed_rpm)
        p[o + K.B_Z] = brg.n_balls
        p[o + K.B_KN] = _kn(brg, r.series)
        p[o + K.B_U] = c.clearance_um * 1e-6
        p[o + K.B_WC] = 2.0 * np.pi * f["fc"] * rolling
        p[o + K.B_TH0] = th0
        # the balls' angles at t = 0, theta_0 + 2 pi j / Z (docs/model.md section 16)
        if not 0 < brg.n_balls <= K.MAX_BALLS:  # BearingConfig's bound, checked there first
            raise invalid(f"rotor.{('front', 'rear')[b]}_bearing.n_balls", brg.n_balls,
                          f"at most {K.MAX_BALLS} (the kernel's table of ball angles)",
                          "use a bearing with fewer balls")
        ang = th0 + 2.0 * np.pi * np.arange(brg.n_balls) / brg.n_balls
        tab = K.P_BALLS + 2 * K.MAX_BALLS * b
        p[tab:tab + brg.n_balls] = np.cos(ang)
        p[tab + K.MAX_BALLS:tab + K.MAX_BALLS + brg.n_balls] = np.sin(ang)
    dbrg = 0 if r.defect_bearing == "front" else 1
    defective = front if dbrg == 0 else rear
    p[K.P_DEF_BRG] = dbrg
    if r.ball_size_um > 0.0 and defective.n_balls > 1:  # the test bearing's unequal balls
        p[K.P_BALL_VAR] = 1.0
        p[K.P_BALL_E:K.P_BALL_E + defective.n_balls] = ball_sizes(c.seed, defective.n_balls,
                                                                  r.ball_size_um)
    depths = np.asarray(r.load_modulation, dtype=np.float64)
    if depths.size > K.MAX_LOAD_HARMONICS:
        raise invalid("rotor.load_modulation", list(r.load_modulation),
                      f"at most {K.MAX_LOAD_HARMONICS} depths (the kernel's harmonics)",
                      "drop the higher harmonics (docs/model.md section 20)")
    if depths.any():  # zeros swing nothing: the paper's constant weight, bit for bit
        phi = load_phases(c.seed, depths.size)
        p[K.P_LOAD_N] = depths.size
        p[K.P_LOAD:K.P_LOAD + 2 * depths.size:2] = depths * np.cos(phi)
        p[K.P_LOAD + 1:K.P_LOAD + 2 * depths.size:2] = depths * np.sin(phi)
    if c.defect_mm > 0:
        p[K.P_DEF_ON] = 1.0
        p[K.P_DEF_R] = 0.5 * defective.ball_m
        p[K.P_DEF_TR] = defect_span(defective, c.defect_mm)
        p[K.P_DEF_WB] = (2.0 * np.pi * rolling
                         * characteristic_frequencies(defective, c.speed_rpm)["bsf"])
        p[K.P_DEF_PHI0] = draws["phi0"]
        dm = c.defect_model
        if dm.profile == "edge":
            p[K.P_DEF_PROFILE] = 1.0
            p[K.P_DEF_EXIT] = dm.exit_fraction * 0.5 * p[K.P_DEF_TR]
            s = math.sin(0.25 * p[K.P_DEF_TR])
            p[K.P_DEF_DEEP] = p[K.P_DEF_R] * 2.0 * s * s  # eq. 1 at theta_R / 2
        if dm.contact_share < 1.0:
            from scipy.stats import norm

            p[K.P_DEF_WANDER] = 1.0
            p[K.P_DEF_ZC] = norm.ppf(dm.contact_share)  # -inf at 0: never in the track
            p[K.P_DEF_WAND:K.P_DEF_WAND + 2 * K.WANDER_TERMS] = wander_terms(
                c.seed, dm.wander_hz).ravel()
        _pack_defect_location(p, c, defective, K.P_BRG + dbrg * K.BLOCK)
    p[K.P_NDOF] = 14 if r.flexible_housings else 10
    if r.flexible_housings:
        for b, h in enumerate((r.front_housing, r.rear_housing)):
            o = K.P_HOUS + b * K.HBLOCK
            wx, wy = 2.0 * np.pi * h.freq_x_hz, 2.0 * np.pi * h.freq_y_hz
            p[o + K.H_M] = h.mass_kg
            p[o + K.H_KX] = h.mass_kg * wx * wx
            p[o + K.H_KY] = h.mass_kg * wy * wy
            p[o + K.H_CX] = 2.0 * h.zeta_x * h.mass_kg * wx
            p[o + K.H_CY] = 2.0 * h.zeta_y * h.mass_kg * wy
    sen = c.sensor
    if sen.channel is not None:
        p[K.P_SEN_N] = len(sen.freq_hz)
        p[K.P_SEN_DOF] = channel_dof(sen.channel)[1]
        p[K.P_SEN_D] = sen.direct
        for k, (f, z, g) in enumerate(zip(sen.freq_hz, sen.zeta, sen.gain)):
            p[K.P_SEN_MODES + 3 * k:K.P_SEN_MODES + 3 * k + 3] = (2.0 * np.pi * f, z, g)
    return p


def static_state(p: np.ndarray) -> np.ndarray:
    """The static equilibrium under gravity as a full state (zero velocities, the mount modes
    at rest), in m."""
    nd = int(p[K.P_NDOF])
    u = max(p[K.P_BRG + K.B_U], p[K.P_BRG + K.BLOCK + K.B_U])
    q = np.zeros(nd)
    q[5:10] = -(u + 2e-6)  # sag past the clearance so that balls carry load from the start
    status = K.static_equilibrium(p, q)
    if status != K.OK:
        raise SimulationError(f"static equilibrium: {STATUS_MESSAGES[status]}")
    y0 = np.zeros(2 * nd + 2 * int(p[K.P_SEN_N]))
    y0[:nd] = q
    return y0


def integrator_settings(it: IntegratorConfig, substeps: int | None = None) -> np.ndarray:
    """The kernel's float64 settings vector of an integrator config (``substeps`` overrides
    the config's)."""
    s = np.zeros(K.N_SETTINGS)
    s[K.S_METHOD] = _METHODS[it.method]
    s[K.S_RTOL] = it.rtol
    s[K.S_ATOL_D] = it.atol_disp_m
    s[K.S_ATOL_V] = it.atol_vel_m_s
    s[K.S_SUBSTEPS] = it.substeps if substeps is None else substeps
    s[K.S_MAX_STEPS] = it.max_steps
    return s


def _timing(c: SimulateConfig) -> tuple[float, float, int, int, int]:
    """(t_first, dt_internal, n_internal, n_out, edge_before) of a record."""
    ov = c.oversample
    n_out = int(round(c.duration_s * c.sample_rate_hz))
    dt_int = 1.0 / (c.sample_rate_hz * ov)
    edge_before = min(_EDGE, int(math.floor(c.settle_s * c.sample_rate_hz + 1e-9))) if ov > 1 else 0
    edge_after = _EDGE if ov > 1 else 0
    n_int = (n_out + edge_before + edge_after) * ov
    t_first = c.settle_s - edge_before * ov * dt_int
    return max(t_first, 0.0), dt_int, n_int, n_out, edge_before


@lru_cache(maxsize=None)
def _decimation_taps(ov: int) -> tuple[np.ndarray, int]:
    """``resample_poly(x, 1, ov)``'s filter as its upfirdn call gets it (scipy's firwin with the
    Kaiser window, beta 5, half length 10 ov, zero-padded in front to a multiple of ov), and the
    output samples it drops in front."""
    half_len = 10 * ov
    h = firwin(2 * half_len + 1, 1.0 / ov, window=("kaiser", 5.0))
    n_pre_pad = ov - half_len % ov
    taps = np.concatenate((np.zeros(n_pre_pad), h))
    taps.setflags(write=False)
    return taps, (half_len + n_pre_pad) // ov


def _decimate(raw: np.ndarray, ov: int, n_out: int, edge_before: int) -> np.ndarray:
    """Anti-aliasing low-pass and downsampling by ``ov``: scipy's ``resample_poly(raw, 1, ov,
    axis=-1)[..., edge_before:edge_before + n_out]`` bit for bit (linear phase), by the kernel
    ``decimate``, which computes only the kept samples."""
    if ov == 1:
        return raw[..., :n_out]
    taps, pre = _decimation_taps(ov)
    x = np.ascontiguousarray(raw, dtype=np.float64).reshape(-1, raw.shape[-1])
    out = np.empty((x.shape[0], n_out))
    K.decimate(x, taps, ov, pre + edge_before, out)
    return out.reshape(raw.shape[:-1] + (n_out,))


def state_channels(n_dof: int = 10) -> np.ndarray:
    """Channel codes of the whole state of a model with ``n_dof`` displacements and no sensor
    path (displacements, then velocities): sampling these stops a case in a state from which
    ``sample_from`` can restart it."""
    return np.array([(K.CH_DISP, i) for i in range(n_dof)] +
                    [(K.CH_VEL, i) for i in range(n_dof)], dtype=np.int64)


#: ``state_channels`` of the paper's model (rigid housings): its 20 states
STATE_CHANNELS = state_channels(10)


def sample_from(params: np.ndarray, y0: np.ndarray, t0: np.ndarray, t_first: np.ndarray,
                dt_out: np.ndarray, channels: np.ndarray, settings: np.ndarray, n_out: int
                ) -> tuple[np.ndarray, np.ndarray, dict[int, str]]:
    """Integrate cases in parallel, each from its state ``y0[k]`` at time ``t0[k]``, sampling
    ``channels`` (codes, as ``parse_channels`` gives) ``n_out`` times at
    ``t_first[k] + i dt_out[k]``: the integrator's own dense output, no decimation.

    ``params`` and ``settings`` are rows of :class:`Case` parameter vectors and
    :func:`integrator_settings`. One case per parallel chunk, since costs may differ by much.
    Returns ``(samples (n, n_channels, n_out), accepted steps (n,), {case: failure})``.
    """
    import numba

    n = params.shape[0]
    out = np.empty((n, channels.shape[0], n_out))
    status = np.zeros(n, dtype=np.int64)
    counters = np.zeros((n, 2), dtype=np.int64)
    c = np.ascontiguousarray
    with numba.parallel_chunksize(1):
        K.sample_batch(c(params), c(y0), c(t0, dtype=np.float64), c(t_first, dtype=np.float64),
                       c(dt_out, dtype=np.float64), c(channels), c(settings), out, status,
                       counters)
    failures = {k: STATUS_MESSAGES.get(int(st), f"status {st}")
                for k, st in enumerate(status) if st != K.OK}
    return out, counters[:, 0].copy(), failures


# --------------------------------------------------------------------------- noise


def unit_noise(shape: tuple[int, ...], seed: int) -> np.ndarray:
    """The case's standard-normal measurement noise (float32, the signals' precision), from
    the second child of its seed."""
    return seed_stream(seed, 1).standard_normal(shape, dtype=np.float32)


def add_noise(signals: np.ndarray, snr_db: float, seed: int,
              unit: np.ndarray | None = None, power: np.ndarray | None = None) -> np.ndarray:
    """White Gaussian measurement noise at ``snr_db = 10 log10(P_signal / P_noise)`` per channel.

    ``P_signal`` is the channel's variance (its mean, such as the static sag of a displacement,
    carries no information a sensor would keep). The unit noise comes from the second child of
    ``SeedSequence(seed)`` (``unit_noise``; pass it as ``unit`` to draw it once for many SNRs)
    and is the same at every SNR, so one clean record can be written at many SNRs; ``power``
    may pass the channels' variances, shape ``(n_channels, 1)``, computed once for them all.
    ``inf`` returns the input unchanged.
    """
    snr = float(snr_db)
    if math.isnan(snr):
        raise UserError("snr_db must be a number in dB or inf, got nan")
    if math.isinf(snr) and snr > 0:
        return signals
    x = np.asarray(signals)
    if unit is None:
        unit = unit_noise(x.shape, seed)
    var = x.var(axis=-1, keepdims=True, dtype=np.float64) if power is None else power
    sigma = np.sqrt(var / 10.0 ** (snr / 10.0)).astype(x.dtype)
    return (x + sigma * unit).astype(x.dtype, copy=False)


# --------------------------------------------------------------------------- public API


@dataclass
class Case:
    """A validated case, packed for the kernels: its config, parameter vector, static state,
    random draws and the defective bearing's frequencies."""

    cfg: SimulateConfig
    params: np.ndarray
    y0: np.ndarray
    draws: dict
    freqs: dict

    @property
    def n_dof(self) -> int:
        """Displacement degrees of freedom: 10 (rigid housings) or 14."""
        return int(self.params[K.P_NDOF])

    def channel_codes(self) -> tuple[tuple[str, ...], np.ndarray]:
        """``parse_channels`` of this case's channels, its housings and its sensor path."""
        c = self.cfg
        return parse_channels(c.channels, c.rotor.flexible_housings, c.sensor.channel)


def prepare(cfg: SimulateConfig, where: str = "") -> Case:
    """Validate a normalised case (``brsbench.config.load``) and pack it: the bearings, the
    defect against the ball, the random draws, the parameter vector, the static equilibrium."""
    front, rear = _validate_rotor(cfg.rotor)
    defective = front if cfg.rotor.defect_bearing == "front" else rear
    _validate_case(cfg, defective, where)
    try:
        _validate_options(cfg)
    except UserError as err:  # its messages start with the key: name the case before it
        if not where:
            raise
        raise UserError(f"{where}{err}") from None
    draws = case_draws(cfg.seed)
    p = pack_params(cfg, front, rear, draws)
    try:
        y0 = static_state(p)
    except SimulationError as err:
        raise SimulationError(f"{where or 'case'} {_describe(cfg)}: {err}") from None
    freqs = characteristic_frequencies(defective, cfg.speed_rpm)
    return Case(cfg, p, y0, draws, freqs)


def _describe(c: SimulateConfig) -> str:
    return (f"(seed={c.seed}, speed_rpm={c.speed_rpm:g}, defect_mm={c.defect_mm:g}, "
            f"clearance_um={c.clearance_um:g}, defect_bearing={c.rotor.defect_bearing})")


def _finish(prep: Case, raw: np.ndarray, names: tuple, counters: np.ndarray) -> Simulation:
    c = prep.cfg
    _, _, _, n_out, edge_before = _timing(c)
    sig = _decimate(raw, c.oversample, n_out, edge_before).astype(np.float32)
    accel = [code != K.CH_DISP and code != K.CH_VEL for code in prep.channel_codes()[1][:, 0]]
    paths = None
    m = c.measurement
    if m.background_structure_share > 0 and m.background_rms > 0:  # housings (validated)
        paths = [structure_path(name, c.rotor.front_housing if name.endswith("2")
                                else c.rotor.rear_housing, c.sensor) if is_acc else None
                 for name, is_acc in zip(names, accel)]
    sig = apply_chain(sig, accel, c.sample_rate_hz, c.speed_rpm / 60.0, m, c.seed, paths)
    sig = add_noise(sig, c.snr_db, c.seed)
    params = {"speed_rpm": float(c.speed_rpm), "defect_mm": float(c.defect_mm),
              "clearance_um": float(c.clearance_um), "snr_db": float(c.snr_db),
              "seed": int(c.seed), "slip_pct": float(c.slip_pct),
              "defect": bool(c.defect_mm > 0), "defect_location": c.defect_location,
              **prep.draws,
              "frequencies": prep.freqs}
    stats = {"steps": int(counters[0]), "rejected": int(counters[1])}
    return Simulation(signals=np.ascontiguousarray(sig), channels=names,
                      sample_rate_hz=float(c.sample_rate_hz), params=params,
                      config=dataclasses.asdict(c), stats=stats)


def _raise_status(status: int, c: SimulateConfig, index: int | None = None) -> None:
    where = "case" if index is None else f"case {index}"
    raise SimulationError(
        f"{where} {_describe(c)} failed: {STATUS_MESSAGES.get(status, f'status {status}')} "
        f"(integrator.method={c.integrator.method}, rtol={c.integrator.rtol:g}); "
        "try a smaller integrator.rtol or rk4 with more substeps, or check the rotor parameters")


def resolve_config(config: Any = None, **overrides: Any) -> SimulateConfig:
    """The normalised, validated :class:`SimulateConfig` that ``simulate`` would run: every
    value of its declared type and within its range, the bearings and the static equilibrium
    checked. Everything downstream runs (and hashes) this, not the raw input."""
    cfg = _recording(config, overrides)
    prepare(cfg)
    return cfg


def _recording(config: Any, overrides: Mapping[str, Any]) -> SimulateConfig:
    """The normalised config with what every case of it shares checked: the record and the
    integrator (a case's own keys are checked by ``prepare``)."""
    cfg = load(SimulateConfig, config, overrides)
    _validate_recording(cfg)
    return cfg


def simulate(config: Any = None, **kwargs: Any) -> Simulation:
    """Simulate one case of the bearing-rotor model (docs/model.md) and record its channels.

    Keyword arguments are the fields of :class:`brsbench.config.SimulateConfig`
    (``speed_rpm``, ``defect_mm``, ``clearance_um``, ``snr_db``, ``seed``, ``duration_s``,
    ``settle_s``, ``sample_rate_hz``, ``oversample``, ``channels``, ``rotor``, ``integrator``);
    ``config`` (a SimulateConfig, a mapping or a Hydra/OmegaConf node) gives the base they
    override. ``rotor`` and ``integrator`` may be dataclasses or mappings of their fields.

    Returns a :class:`Simulation` with ``signals`` of shape ``(n_channels, n_samples)``.
    Raises ``ValueError`` for bad input and :class:`SimulationError` if the integration fails.
    """
    cfg = _recording(config, kwargs)
    prep = prepare(cfg)
    names, codes = prep.channel_codes()
    t_first, dt_int, n_int, _, _ = _timing(cfg)
    raw = np.empty((len(names), n_int))
    counters = np.zeros(2, dtype=np.int64)
    status = K.simulate_one(prep.params, prep.y0, t_first, dt_int, codes,
                            integrator_settings(cfg.integrator), raw, counters)
    if status != K.OK:
        _raise_status(status, cfg)
    return _finish(prep, raw, names, counters)


def prepare_batch(cases: Sequence[Mapping[str, Any]], config: Any = None, *,
                  names: Sequence[str] | None = None, **common: Any
                  ) -> tuple[SimulateConfig, list[Case]] | None:
    """Every case of a batch validated and prepared as :func:`simulate_batch` runs it (the
    shared config, and per case its keys, ranges, bearings and equilibrium), without
    integrating anything; a refusal names the case (``cases[i].<key>``, or ``names[i]`` in
    its place). None for no case."""
    if isinstance(cases, Mapping):
        raise UserError("cases must be a sequence of mappings, got a single mapping; wrap it "
                        "in a list")
    cases = list(cases)
    if not cases:
        return None
    base = _recording(config, common)
    preps = []
    for i, case in enumerate(cases):
        name = f"cases[{i}]" if names is None else names[i]
        unknown = sorted(set(case) - set(CASE_KEYS))
        if unknown:
            raise UserError(f"{name} has key(s) {unknown} that cannot vary within a batch; "
                            f"per-case keys are {list(CASE_KEYS)}, set the others once")
        try:
            cfg = load(SimulateConfig, base, case) if case else base
        except ValueError as err:
            raise UserError(f"{name}.{err}") from None
        preps.append(prepare(cfg, where=f"{name}."))
    return base, preps


def simulate_batch(cases: Sequence[Mapping[str, Any]], config: Any = None, *,
                   n_threads: int | None = None, **common: Any) -> list[Simulation]:
    """Simulate many cases in parallel over cores (numba ``prange``).

    ``cases``: mappings of per-case keys (``speed_rpm``, ``defect_mm``, ``clearance_um``,
    ``snr_db``, ``seed``, ``rotor``); ``config`` and ``common`` set everything else, as for
    :func:`simulate`, and must agree across the batch. Each case's output equals
    ``simulate(**case, **common)`` bit for bit, whatever the thread count or batch size.
    """
    import numba

    prepared = prepare_batch(cases, config, **common)
    if prepared is None:
        return []
    base, preps = prepared
    names, codes = preps[0].channel_codes()
    for i, p in enumerate(preps):
        if p.y0.shape != preps[0].y0.shape or not np.array_equal(p.channel_codes()[1], codes):
            raise UserError(
                f"cases[{i}] has another state layout than cases[0] (rotor.flexible_housings, "
                "the number of sensor modes or sensor.channel differ); a batch shares them: "
                "simulate such cases in separate batches")
    t_first, dt_int, n_int, _, _ = _timing(base)
    n = len(preps)
    params = np.ascontiguousarray(np.stack([p.params for p in preps]))
    y0 = np.ascontiguousarray(np.stack([p.y0 for p in preps]))
    raw = np.empty((n, len(names), n_int))
    status = np.zeros(n, dtype=np.int64)
    counters = np.zeros((n, 2), dtype=np.int64)
    old = numba.get_num_threads()
    if n_threads is not None:
        if not (isinstance(n_threads, int) and 1 <= n_threads <= numba.config.NUMBA_NUM_THREADS):
            raise invalid("n_threads", n_threads,
                       f"an integer in [1, {numba.config.NUMBA_NUM_THREADS}]",
                       "pass None to use every core")
        numba.set_num_threads(n_threads)
    try:
        K.simulate_batch(params, y0, t_first, dt_int, codes, integrator_settings(base.integrator), raw,
                         status, counters)
    finally:
        numba.set_num_threads(old)
    for i, s in enumerate(status):
        if s != K.OK:
            _raise_status(int(s), preps[i].cfg, i)
    return [_finish(p, raw[i], names, counters[i]) for i, p in enumerate(preps)]
