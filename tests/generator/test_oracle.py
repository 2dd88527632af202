"""Do the numba kernels solve the same equations as an independent scipy implementation?"""

import numpy as np
import pytest

from brsbench.generator import simulate
from oracle import Oracle

FS = 102_400.0
CHANNELS = ["disp_y4", "disp_x2", "vel_y4", "vel_x4", "acc_y4", "acc_x4", "acc_y2", "acc_x1"]
TIGHT = dict(rtol=1e-10, atol_disp_m=1e-16, atol_vel_m_s=1e-13)


def _oracle_channels(sim, case, settle, seed=3, **rotor):
    p = sim.params
    from brsbench.config import RotorConfig

    o = Oracle(**case, theta0_front=p["theta0_front"], theta0_rear=p["theta0_rear"],
               phi0=p["phi0"], rotor=RotorConfig(**rotor), seed=seed)
    t = settle + np.arange(sim.signals.shape[1]) / FS
    s = o.solve(t)
    a = np.array([o.accel(ti, s[:, i]) for i, ti in enumerate(t)]).T
    out = {}
    for name in sim.channels:
        kind, axis, node = name[:-2].rstrip("_"), name[-2], int(name[-1])
        dof = (0 if axis == "x" else 5) + node - 1
        out[name] = {"disp": s[dof], "vel": s[10 + dof], "acc": a[dof]}[kind]
    return out


@pytest.mark.parametrize("case, rotor", [
    (dict(speed_rpm=4000.0, defect_mm=0.6, clearance_um=1.0), {}),
    (dict(speed_rpm=6000.0, defect_mm=0.3, clearance_um=3.0),
     dict(defect_bearing="front", series="paper_eq3")),
    (dict(speed_rpm=20000.0, defect_mm=0.0, clearance_um=0.0), {}),
    # section 17: the test bearing's balls of unequal sizes, with and without eq. 1's defect
    (dict(speed_rpm=4000.0, defect_mm=0.6, clearance_um=1.0), dict(ball_size_um=0.5)),
    (dict(speed_rpm=6000.0, defect_mm=0.0, clearance_um=3.0),
     dict(ball_size_um=1.0, defect_bearing="front")),
    # section 20: the rotor's weight swinging at the shaft's first three harmonics
    (dict(speed_rpm=6000.0, defect_mm=0.6, clearance_um=1.0),
     dict(load_modulation=[0.3, 0.0, 0.5])),
])
def test_kernels_agree_with_scipy(case, rotor):
    settle = 0.004
    sim = simulate(**case, seed=3, settle_s=settle, duration_s=0.008, sample_rate_hz=FS,
                   oversample=1, channels=CHANNELS, rotor=rotor, integrator=TIGHT)
    ref = _oracle_channels(sim, case, settle, **rotor)
    for name in CHANNELS:
        got = sim[name].astype(np.float64)
        want = ref[name]
        # float32 output: allow its rounding of the static offset on displacement channels
        tol = 2e-6 * max(np.abs(want).max(), 1e-300)
        assert np.max(np.abs(got - want)) <= tol, name
        assert np.std(want) > 0


HOUSED = dict(flexible_housings=True,
              front_housing=dict(mass_kg=3.0, freq_x_hz=2500.0, freq_y_hz=3500.0, zeta_x=0.03,
                                 zeta_y=0.05),
              rear_housing=dict(mass_kg=1.5, freq_x_hz=4000.0, freq_y_hz=2800.0, zeta_x=0.02,
                                zeta_y=0.04))
SENSOR = dict(channel="acc_yh4", direct=0.5, freq_hz=[3200.0, 4500.0], zeta=[0.02, 0.05],
              gain=[1.0, 0.5])


def test_housings_and_the_sensor_path_agree_with_scipy():
    """The housings' equations (docs/model.md section 10) and the mount modes (section 11),
    written plainly in the oracle, against the kernels: rotor, housing and sensor channels."""
    from brsbench.config import RotorConfig, load

    case = dict(speed_rpm=4000.0, defect_mm=0.4, clearance_um=2.0)
    channels = ["disp_y4", "acc_y4", "acc_x2", "disp_yh4", "vel_xh2", "acc_xh4", "acc_yh2",
                "acc_yh4"]
    settle = 0.004
    sim = simulate(**case, seed=5, settle_s=settle, duration_s=0.008, sample_rate_hz=FS,
                   oversample=1, channels=channels, rotor=HOUSED, sensor=SENSOR,
                   integrator=TIGHT)
    p = sim.params
    modes = [(2 * np.pi * f, z, g) for f, z, g in zip(SENSOR["freq_hz"], SENSOR["zeta"],
                                                      SENSOR["gain"])]
    o = Oracle(**case, theta0_front=p["theta0_front"], theta0_rear=p["theta0_rear"],
               phi0=p["phi0"], rotor=load(RotorConfig, HOUSED), sensor=(13, 0.5, modes))
    t = settle + np.arange(sim.signals.shape[1]) / FS
    s = o.solve(t)
    a = np.array([o.accel(ti, s[:, i]) for i, ti in enumerate(t)]).T
    dofs = {"y4": 8, "x2": 1, "yh4": 13, "xh2": 10, "xh4": 11, "yh2": 12}
    for name in channels:
        kind, where = name.split("_")
        if name == SENSOR["channel"]:
            want = np.array([o.sensor_reading(ti, s[:, i]) for i, ti in enumerate(t)])
        else:
            d = dofs[where]
            want = {"disp": s[d], "vel": s[14 + d], "acc": a[d]}[kind]
        got = sim[name].astype(np.float64)
        tol = 2e-6 * max(np.abs(want).max(), 1e-300)
        assert np.max(np.abs(got - want)) <= tol, name
        assert np.std(want) > 0, name


@pytest.mark.parametrize("location, model, seed", [
    ("ball", dict(profile="rough", roughness_um=0.5, jitter_pct=3.0), 3),
    ("outer", dict(profile="paper"), 3),
    ("inner", dict(profile="paper"), 3),
    ("outer", dict(profile="rough", roughness_um=1.0), 4),
    ("inner", dict(profile="rough", roughness_um=1.0, roughness_corr_um=20.0), 3),
])
def test_race_defects_and_the_rough_profile_agree_with_scipy(location, model, seed):
    """Section 14 written plainly in the oracle (each ball's own angle over the race defect,
    the contact's average by quadrature, the pass offsets by a Python splitmix64) against the
    kernels; the defect must be seen in the record (it moves it far beyond the tolerance)."""
    from brsbench.config import DefectModelConfig, load

    case = dict(speed_rpm=4000.0, defect_mm=0.6, clearance_um=1.0)
    settle = 0.004
    kw = dict(seed=seed, settle_s=settle, duration_s=0.008, sample_rate_hz=FS, oversample=1,
              integrator=TIGHT)
    sim = simulate(**case, **kw, channels=["disp_y4", "acc_y4", "acc_x4"],
                   defect_location=location, defect_model=model)
    healthy = simulate(**{**case, "defect_mm": 0.0}, **kw, channels=["acc_y4"])
    p = sim.params
    o = Oracle(**case, theta0_front=p["theta0_front"], theta0_rear=p["theta0_rear"],
               phi0=p["phi0"], location=location, defect_model=load(DefectModelConfig, model),
               seed=seed)
    t = settle + np.arange(sim.signals.shape[1]) / FS
    s = o.solve(t)
    a = np.array([o.accel(ti, s[:, i]) for i, ti in enumerate(t)]).T
    for name, want in (("disp_y4", s[8]), ("acc_y4", a[8]), ("acc_x4", a[3])):
        got = sim[name].astype(np.float64)
        assert np.max(np.abs(got - want)) <= 2e-6 * np.abs(want).max(), name
    moved = np.abs(sim["acc_y4"] - healthy["acc_y4"]).max()
    assert moved > 1e-3 * np.abs(sim["acc_y4"]).max()
