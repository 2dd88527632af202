"""Do the shared spectra and statistics routines give the closed forms of a sine?"""

import math

import numpy as np
import pytest

from brsbench.analysis.spectra import (amplitude_spectrum, band_energies, refined_peak,
                                        time_statistics)

RATE = 1000.0


def sine(f, amp=2.0, n=1000):
    t = np.arange(n) / RATE
    return amp * np.sin(2 * np.pi * f * t)


@pytest.mark.parametrize("f", [101.0, 101.3, 101.5, 250.8])
def test_refined_peak_finds_a_sine_between_bins(f):
    freqs, amp = amplitude_spectrum(sine(f), RATE)  # 1-Hz bins
    found, k = refined_peak(freqs, amp, f * 1.01)  # searched within 3 % of a guess 1 % off
    assert abs(found - f) < 0.1  # a tenth of a bin; the nearest bin alone is off by up to 0.5
    assert abs(freqs[k] - f) <= 0.5


def test_refined_peak_refuses_a_line_outside_the_spectrum():
    freqs, amp = amplitude_spectrum(sine(100.0), RATE)
    with pytest.raises(ValueError, match="outside the spectrum"):
        refined_peak(freqs, amp, 2000.0)


def test_time_statistics_of_a_sine():
    x = sine(2.0, amp=2.0)[None, :]  # two whole periods, 500 samples each
    st = time_statistics(x)
    assert st["rms"][0] == pytest.approx(2.0 / math.sqrt(2), rel=1e-9)
    assert st["kurtosis"][0] == pytest.approx(1.5, rel=1e-9)
    assert st["skewness"][0] == pytest.approx(0.0, abs=1e-9)
    assert st["crest"][0] == pytest.approx(math.sqrt(2), rel=1e-6)
    assert st["shape"][0] == pytest.approx(math.pi / (2 * math.sqrt(2)), rel=1e-4)
    assert st["peak_to_peak"][0] == pytest.approx(4.0, rel=1e-6)


def test_band_energies_put_a_sine_in_its_band():
    x = np.stack([sine(60.0), sine(440.0)])
    share = band_energies(x, 4)  # 4 bands over 0-500 Hz
    np.testing.assert_allclose(share.sum(-1), 1.0, rtol=1e-12)
    assert share[0].argmax() == 0 and share[0, 0] > 0.999
    assert share[1].argmax() == 3 and share[1, 3] > 0.999
