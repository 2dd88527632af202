"""The kernel against its stored reference (tests/golden/kernel_ref.npz, made by commit 1ea5dcb,
the kernel before issue 21's speed-ups, with scripts/make_kernel_reference.py): a short default
case and a short housing case (flexible housings, a two-mode sensor path, the edge impact, the
wander), raw oversampled float64 output, step counts and finished float32 signals.

The speed-ups that only reorganised work (the recording evaluating only what it records,
inlined helpers, the wander gate once per pass, views that hold no reference) left every output
equal to the last bit; those that change the arithmetic (the contact sums in the cage's frame
over a table of ball angles, the inline sincos: docs/model.md section 16) may move each channel
by round-off only: at most 1e-6 of its peak (issue 21; these short cases move by under 1e-8,
the bench's 1 s default and housing cases by 4.4e-8 and 1.5e-7, a thousand times below the
integrator's own error), the same accepted and rejected steps.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

from brsbench.generator import simulate

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
from make_kernel_reference import CASES, raw_output  # noqa: E402

REF = Path(__file__).resolve().parents[1] / "golden" / "kernel_ref.npz"


@pytest.fixture(scope="module")
def ref():
    with np.load(REF) as z:
        return {k: z[k] for k in z.files}


#: each channel's largest departure from the reference, as a share of its peak
ROUND_OFF = 1e-6


def _share_of_peak(got, want):
    peak = np.abs(want).max(axis=-1)
    assert (peak > 0).all()
    return (np.abs(got.astype(np.float64) - want).max(axis=-1) / peak).max()


@pytest.mark.parametrize("name", sorted(CASES))
def test_kernel_output_agrees_with_the_reference_to_round_off(ref, name):
    raw, counters = raw_output(CASES[name])
    np.testing.assert_array_equal(counters, ref[f"{name}_counters"])
    assert raw.shape == ref[f"{name}_raw"].shape
    assert _share_of_peak(raw, ref[f"{name}_raw"]) <= ROUND_OFF
    signals = simulate(**CASES[name]).signals
    assert signals.dtype == ref[f"{name}_signals"].dtype
    assert _share_of_peak(signals, ref[f"{name}_signals"]) <= ROUND_OFF
    # the reference is 1ea5dcb's, not this kernel's: one remade by the arithmetic it checks
    # would pass any bound, so a record equal to it bit for bit means it was remade
    assert not np.array_equal(raw, ref[f"{name}_raw"])


def test_the_bound_catches_a_change_above_round_off(ref):
    raw = ref["default_raw"].copy()
    raw[0, raw.shape[1] // 2] += 2e-6 * np.abs(raw[0]).max()
    assert _share_of_peak(raw, ref["default_raw"]) > ROUND_OFF


def test_the_kernel_sincos_is_within_two_ulp_of_the_library():
    from brsbench.generator import _kernels as K

    rng = np.random.default_rng(0)
    quarter = np.pi / 2 * np.arange(-2000, 2001)
    x = np.r_[rng.uniform(-4.0, 4.0, 20000), rng.uniform(-3e3, 3e3, 20000),
              rng.uniform(-7e5, 7e5, 20000), quarter, np.nextafter(quarter, np.inf),
              np.nextafter(quarter, -np.inf), quarter + np.pi / 4, 0.0, -0.0, 1e-300,
              2e6, -3e7, 1e12]  # the last three past SINCOS_MAX: the library's
    got = np.array([K.sincos(v) for v in x])
    want = np.c_[np.sin(x), np.cos(x)]
    # in units of the last place of the larger of sin and cos (the size of both errors)
    ulp = np.spacing(np.maximum(np.abs(want).max(axis=1), 1e-300))[:, None]
    assert (np.abs(got - want) <= 2 * ulp).all(), np.abs(got - want).max(axis=0)


@pytest.mark.parametrize("ov", [2, 3, 4, 8])
def test_the_decimator_equals_resample_poly_bit_for_bit(ov):
    from scipy.signal import resample_poly

    from brsbench.generator.simulate import _decimate

    rng = np.random.default_rng(ov)
    for n_out, edge in [(700, 10), (37, 0), (9, 3), (3, 1)]:
        x = rng.standard_normal((3, (n_out + edge + 10) * ov))
        want = resample_poly(x, 1, ov, axis=-1)[..., edge:edge + n_out]
        np.testing.assert_array_equal(_decimate(x, ov, n_out, edge), want)
        np.testing.assert_array_equal(_decimate(x[1], ov, n_out, edge), want[1])


def test_the_ball_table_refuses_more_balls_than_it_holds():
    import dataclasses

    from brsbench.config import SimulateConfig
    from brsbench.errors import UserError
    from brsbench.generator import _kernels as K
    from brsbench.generator.geometry import get_bearing
    from brsbench.generator.simulate import pack_params

    b = get_bearing("7009C")
    many = dataclasses.replace(b, n_balls=K.MAX_BALLS + 1)  # past BearingConfig's own check
    draws = {"theta0_front": 0.1, "theta0_rear": 0.2, "phi0": 0.3}
    cfg = SimulateConfig()
    for front, rear, key in ((many, b, "rotor.front_bearing.n_balls"),
                             (b, many, "rotor.rear_bearing.n_balls")):
        with pytest.raises(UserError, match=key):
            pack_params(cfg, front, rear, draws)
    p = pack_params(cfg, b, b, draws)  # and a table it does hold is the balls' angles
    tab = K.P_BALLS + 2 * K.MAX_BALLS
    want = 0.2 + 2 * np.pi * np.arange(b.n_balls) / b.n_balls
    np.testing.assert_allclose(p[tab:tab + b.n_balls], np.cos(want), atol=1e-15)
    np.testing.assert_allclose(p[tab + K.MAX_BALLS:tab + K.MAX_BALLS + b.n_balls], np.sin(want),
                               atol=1e-15)
    assert not p[tab + b.n_balls:tab + K.MAX_BALLS].any()


def test_the_kernel_runs_as_plain_python_for_debugging():
    """NUMBA_DISABLE_JIT=1 (the usual way to step through or cover numba code) runs the same
    equations in Python: the borrowed views are the arrays themselves there."""
    import os
    import subprocess
    import sys
    import tempfile

    case = dict(speed_rpm=4000.0, defect_mm=0.3, duration_s=0.002, settle_s=0.0,
                sample_rate_hz=25600.0, channels=["acc_y4"])
    code = ("import sys, numpy as np; from brsbench.generator import simulate; "
            f"np.save(sys.argv[1], simulate(**{case!r}).signals)")
    with tempfile.TemporaryDirectory() as d:
        plain = os.path.join(d, "plain.npy")
        env = dict(os.environ, NUMBA_DISABLE_JIT="1")
        subprocess.run([sys.executable, "-c", code, plain], env=env, check=True, timeout=600,
                       capture_output=True)
        got = np.load(plain)
    want = simulate(**case).signals
    assert got.shape == want.shape
    assert np.abs(got - want).max() <= 1e-6 * np.abs(want).max()
