"""The statistics a record is compared with a real machine's by, on constructed records."""

import numpy as np
import pytest

from brsbench.analysis.realism import BANDS_HZ, compare, markdown, record_summary
from brsbench.analysis.spectra import band_shares, resample

FS = 12000.0


def test_band_shares_of_a_tone_and_of_white_noise():
    t = np.arange(24000) / FS
    x = np.sin(2 * np.pi * 3500.0 * t)
    shares = band_shares(x, FS, list(BANDS_HZ))
    assert shares[3] == pytest.approx(1.0, abs=1e-9)  # 3-4 kHz
    w = np.random.default_rng(0).standard_normal((50, 4096))
    np.testing.assert_allclose(band_shares(w, FS, list(BANDS_HZ)).mean(0),
                               [1 / 6, 1 / 6, 1 / 6, 1 / 6, 1 / 3], atol=0.01)


def test_resample_keeps_a_tone_and_refuses_awkward_ratios():
    t = np.arange(48000) / 48000.0
    x = np.sin(2 * np.pi * 1000.0 * t)
    y = resample(x, 48000.0, 12000.0)
    assert y.size == 12000
    t12 = np.arange(12000) / 12000.0
    np.testing.assert_allclose(resample(x, 48000.0, 48000.0), x)
    np.testing.assert_allclose(y[200:-200], np.sin(2 * np.pi * 1000.0 * t12)[200:-200],
                               atol=1e-3)
    with pytest.raises(ValueError, match="ratio of integers"):
        resample(x, 48000.0, 12345.678)


def test_record_summary_finds_a_modulated_line_and_a_gaussian_kurtosis():
    rng = np.random.default_rng(1)
    n = 20480
    t = np.arange(n) / FS
    carrier = np.sin(2 * np.pi * 3300.0 * t)
    x = (1.0 + 0.8 * np.cos(2 * np.pi * 141.0 * t)) * carrier + 0.1 * rng.standard_normal(n)
    s = record_summary(x, FS, {"fc": 11.9, "bsf": 70.5, "fb": 141.0})
    assert s["lines_db"]["2BSF"] > 30.0  # the envelope line at the modulation frequency
    assert abs(s["lines_db"]["FTF"]) < 10.0 and abs(s["lines_db"]["BSF"]) < 10.0
    assert s["top_line_hz"] == pytest.approx(3300.0, abs=2 * FS / n)
    g = record_summary(rng.standard_normal(n), FS, {"fc": 11.9, "bsf": 70.5, "fb": 141.0})
    assert g["kurtosis"] == pytest.approx(3.0, abs=0.3)
    assert g["rms"] == pytest.approx(1.0, rel=0.05)


def test_compare_marks_in_overlaps_and_out():
    """A source covers a real condition when the real median lies in its central 90 %."""
    def rec(v):
        return {"rms": v, "kurtosis": 3.0, "shares": [0.2] * 5, "top_line_hz": 3000.0,
                "lines_db": {"FTF": 0.0, "BSF": 0.0, "2BSF": 0.0}}

    real = {"healthy": [rec(1.0), rec(2.0)]}  # median 1.5
    wide = [rec(v) for v in np.linspace(0.0, 10.0, 101)]  # central 90 %: [0.5, 9.5]
    rows = compare(real, {"a": {"healthy": wide},
                          "b": {"healthy": [rec(2.0)] + [rec(v) for v in np.linspace(2.5, 3, 30)]},
                          "c": {"healthy": [rec(5.0)]}})
    rms = next(r for r in rows if r["quantity"] == "rms")
    assert (rms["a inside"], rms["b inside"], rms["c inside"]) == ("in", "overlaps", "out")
    assert rms["a central"] == pytest.approx((0.5, 9.5))
    assert "**out**" in markdown(rows, ["a", "b", "c"])
    # a median at the edge of the whole range but outside the central 90 % is not covered
    edge = {"healthy": [rec(1.5)] + [rec(v) for v in np.linspace(3, 4, 40)]}
    row = next(r for r in compare(real, {"e": edge}) if r["quantity"] == "rms")
    assert row["e inside"] == "overlaps"


def test_level_is_relative_to_each_sources_own_healthy_records():
    def rec(v):
        return {"rms": v, "kurtosis": 3.0, "shares": [0.2] * 5, "top_line_hz": 3000.0,
                "lines_db": {"FTF": 0.0, "BSF": 0.0, "2BSF": 0.0}}

    real = {"healthy": [rec(1.0)], "ball": [rec(3.0)]}
    sim = {"healthy": [rec(10.0)], "ball": [rec(20.0), rec(40.0)]}  # levels 2 and 4
    rows = compare(real, {"s": sim})
    level = next(r for r in rows if r["quantity"] == "level re healthy"
                 and r["condition"] == "ball")
    assert level["real"][0] == pytest.approx(3.0)
    assert level["s"][0] == pytest.approx(3.0) and level["s inside"] == "in"
