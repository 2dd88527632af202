"""Is the record sampled as a data-acquisition system would: anti-aliased, without edge effects?"""

import numpy as np
import pytest

from brsbench.generator import simulate
from brsbench.analysis.spectra import amplitude_spectrum

CASE = dict(speed_rpm=4000.0, defect_mm=0.3, seed=5, channels=["acc_y4", "vel_y4"])


def test_a_longer_record_begins_with_the_shorter_one():
    # the decimation filter's margins lie outside the record: its ends are not filter edges
    short = simulate(**CASE, duration_s=0.1)
    long = simulate(**CASE, duration_s=0.2)
    n = short.signals.shape[1]
    scale = np.abs(long.signals).max(axis=1, keepdims=True)
    np.testing.assert_allclose(short.signals / scale, long.signals[:, :n] / scale, atol=1e-6)


def test_decimation_removes_aliasing():
    # decimating from 4x and from 8x gives the same spectrum below 80 % of Nyquist; plain point
    # sampling (oversample=1) folds the defect pulses' high frequencies back into that band
    rec = {ov: simulate(**CASE, duration_s=0.5, oversample=ov) for ov in (1, 4, 8)}
    fs = rec[4].sample_rate_hz
    band = None
    spectra = {}
    for ov, sim in rec.items():
        freqs, amp = amplitude_spectrum(sim["acc_y4"], fs)
        band = (freqs > 100) & (freqs < 0.4 * fs)
        spectra[ov] = amp[band]
    def err(a, b):
        return np.linalg.norm(a - b) / np.linalg.norm(b)
    assert err(spectra[4], spectra[8]) < 0.02
    assert err(spectra[1], spectra[8]) > 5 * err(spectra[4], spectra[8])


def test_sample_count_and_rate():
    sim = simulate(**CASE, duration_s=0.123, sample_rate_hz=10000.0, oversample=3)
    assert sim.signals.shape == (2, 1230)
    assert sim.sample_rate_hz == 10000.0


@pytest.mark.parametrize("settle", [0.0, 0.0002])
def test_records_that_start_at_or_near_the_equilibrium(settle):
    sim = simulate(**CASE, duration_s=0.01, settle_s=settle)
    assert sim.signals.shape == (2, 256)
    assert np.all(np.isfinite(sim.signals))
