"""Are the linearised model's natural frequencies those of the simulated rotor?

The eigenvalues of the mass and stiffness matrices at the static equilibrium must be the
frequencies at which the nonlinear simulator rings after a small kick, with damping and
unbalance off and the shaft nearly still (so the balls do not move).
"""

import numpy as np
import pytest

from brsbench.config import SimulateConfig
from brsbench.generator.linear import linearize
from brsbench.generator.simulate import (integrator_settings, parse_channels, prepare,
                                         sample_from)
from brsbench.analysis.spectra import amplitude_spectrum

UNDAMPED = dict(c12=0.0, c23=0.0, c34=0.0, c45=0.0, c_n=0.0, e_um=0.0)


def test_model_md_figures():
    lm = linearize()
    f = lm.natural_frequencies()
    assert f[0] == pytest.approx(320, rel=0.03)  # first x mode
    assert f[1] == pytest.approx(520, rel=0.03)  # first y mode
    rear = lm.bearing_stiffness["rear"]
    assert rear["kxx"] == pytest.approx(2e7, rel=0.1)
    assert rear["kyy"] == pytest.approx(6e7, rel=0.1)
    assert -lm.q0[5:].mean() * 1e6 == pytest.approx(2.4, rel=0.1)  # static sag, um


def test_eigenvalues_are_the_simulated_ringing_frequencies():
    cfg = SimulateConfig(speed_rpm=0.01, defect_mm=0.0, clearance_um=1.0, duration_s=2.0,
                         sample_rate_hz=10240.0, oversample=1)
    cfg.integrator.atol_disp_m, cfg.integrator.atol_vel_m_s = 1e-16, 1e-13
    for k, v in UNDAMPED.items():
        setattr(cfg.rotor, k, v)
    lm = linearize(cfg)
    prep = prepare(cfg)
    _, shapes = lm.modes()
    y0 = prep.y0.copy()
    # a kick of about 1 nm, linear about the equilibrium, with every mode in it
    kick = (shapes / np.abs(shapes).max(axis=0)).sum(axis=1)
    y0[:10] += 1e-9 * kick / np.abs(kick).max()
    names, codes = parse_channels([f"disp_{a}{n}" for a in "xy" for n in range(1, 6)])
    n = int(cfg.duration_s * cfg.sample_rate_hz)
    out, _, failures = sample_from(prep.params[None], y0[None], np.zeros(1), np.zeros(1),
                                   np.full(1, 1.0 / cfg.sample_rate_hz), codes,
                                   integrator_settings(cfg.integrator)[None], n)
    assert failures == {}
    out = out[0]
    freqs, amp = amplitude_spectrum(out, cfg.sample_rate_hz)
    total = amp.sum(axis=0)
    df = freqs[1] - freqs[0]
    # the ten largest local maxima of the summed spectrum are the ten modes
    inner = (total[1:-1] > total[:-2]) & (total[1:-1] > total[2:]) & (freqs[1:-1] > 50.0)
    idx = np.where(inner)[0] + 1
    peaks = np.sort(freqs[idx[np.argsort(total[idx])[-10:]]])
    np.testing.assert_allclose(peaks, lm.natural_frequencies(), atol=1.5 * df)
