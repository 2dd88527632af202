"""Same config and seed, same bytes: across calls, batch sizes, batch order and thread counts."""

import numba
import numpy as np
import pytest

from brsbench.generator import add_noise, simulate, simulate_batch

SHORT = dict(duration_s=0.05, settle_s=0.02)
CASES = [dict(speed_rpm=4000.0, defect_mm=0.3, seed=1),
         dict(speed_rpm=6000.0, defect_mm=0.0, seed=2, snr_db=5.0),
         dict(speed_rpm=12000.0, defect_mm=0.15, clearance_um=2.0, seed=3),
         dict(speed_rpm=3000.0, defect_mm=0.6, seed=4, rotor={"defect_bearing": "front"})]


def test_same_seed_same_bytes():
    a = simulate(**CASES[0], **SHORT)
    b = simulate(**CASES[0], **SHORT)
    assert a.signals.tobytes() == b.signals.tobytes()
    assert a.signals.dtype == np.float32


def test_seed_draws_the_phases():
    a = simulate(**{**CASES[0], "seed": 1}, **SHORT)
    b = simulate(**{**CASES[0], "seed": 2}, **SHORT)
    assert a.params["phi0"] != b.params["phi0"]
    assert not np.array_equal(a.signals, b.signals)


@pytest.mark.parametrize("threads", [1, 2])
def test_batch_equals_single_runs_bit_for_bit(threads):
    if threads > numba.config.NUMBA_NUM_THREADS:
        pytest.skip("needs two cores")
    single = [simulate(**c, **SHORT) for c in CASES]
    batch = simulate_batch(CASES, n_threads=threads, **SHORT)
    for s, b in zip(single, batch):
        assert s.signals.tobytes() == b.signals.tobytes()
        assert s.params == b.params


def test_batch_order_and_size_do_not_matter():
    fwd = simulate_batch(CASES, **SHORT)
    rev = simulate_batch(CASES[::-1], **SHORT)
    one = simulate_batch(CASES[2:3], **SHORT)
    for a, b in zip(fwd, rev[::-1]):
        assert a.signals.tobytes() == b.signals.tobytes()
    assert one[0].signals.tobytes() == fwd[2].signals.tobytes()


def test_noise_reaches_the_requested_snr_and_is_reproducible():
    clean = simulate(**CASES[0], duration_s=0.5)
    for snr in (-4.0, 0.0, 10.0):
        noisy = add_noise(clean.signals, snr, seed=11)
        noise = noisy.astype(np.float64) - clean.signals
        measured = 10 * np.log10(clean.signals.var(axis=1) / noise.var(axis=1))
        np.testing.assert_allclose(measured, snr, atol=0.1)
        assert add_noise(clean.signals, snr, seed=11).tobytes() == noisy.tobytes()
    # one unit noise for every SNR: a record can be written at many SNRs from one simulation
    n0 = add_noise(clean.signals, 0.0, 11).astype(np.float64) - clean.signals
    n10 = add_noise(clean.signals, 10.0, 11).astype(np.float64) - clean.signals
    np.testing.assert_allclose(n0 / np.sqrt(10.0), n10, rtol=1e-3, atol=1e-6)
    assert add_noise(clean.signals, np.inf, 11) is clean.signals


def test_simulate_applies_the_cases_noise():
    clean = simulate(**{**CASES[0], "snr_db": float("inf")}, **SHORT)
    noisy = simulate(**{**CASES[0], "snr_db": 3.0}, **SHORT)
    np.testing.assert_array_equal(noisy.signals, add_noise(clean.signals, 3.0, CASES[0]["seed"]))
