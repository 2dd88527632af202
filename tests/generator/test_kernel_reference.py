"""The kernel against its stored reference (tests/golden/kernel_ref.npz, made by commit 1ea5dcb,
the kernel before issue 21's speed-ups, with scripts/make_kernel_reference.py): a short default
case and a short housing case (flexible housings, a two-mode sensor path, the edge impact, the
wander), raw oversampled float64 output, step counts and finished float32 signals.

The speed-ups that only reorganise work (the recording evaluating only what it records, inlined
helpers, the wander gate once per pass) must leave every output equal to the last bit.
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


@pytest.mark.parametrize("name", sorted(CASES))
def test_kernel_output_is_bit_identical_to_the_reference(ref, name):
    raw, counters = raw_output(CASES[name])
    np.testing.assert_array_equal(counters, ref[f"{name}_counters"])
    np.testing.assert_array_equal(raw, ref[f"{name}_raw"])
    np.testing.assert_array_equal(simulate(**CASES[name]).signals, ref[f"{name}_signals"])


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
