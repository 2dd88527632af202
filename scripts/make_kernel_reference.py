"""Write tests/golden/kernel_ref.npz: the kernel's raw (oversampled, float64) output and the
finished float32 signals of a short default case and a short housing case, with the accepted
and rejected step counts. tests/generator/test_kernel_reference.py compares the current kernel
against it (bit for bit, or within a stated bound). Made by commit 1ea5dcb (the kernel before
issue 21's speed-ups); remake it only when a kernel change is meant to move the outputs.
Usage: python scripts/make_kernel_reference.py [out.npz]
"""

import sys
from pathlib import Path

import numpy as np

from brsbench.generator import simulate
from brsbench.generator import _kernels as K
from brsbench.generator.simulate import _recording, _timing, integrator_settings, prepare

SHORT = dict(duration_s=0.02, settle_s=0.01)
DEFAULT = dict(speed_rpm=4000.0, defect_mm=0.3, clearance_um=1.0, sample_rate_hz=25600.0,
               channels=["acc_x4", "acc_y4", "disp_y4", "vel_x2"], **SHORT)
HOUSED = dict(DEFAULT, channels=["acc_x4", "acc_y4", "acc_yh4", "acc_xh2", "acc_y1"],
              rotor=dict(flexible_housings=True),
              sensor=dict(channel="acc_yh4", freq_hz=[2800.0, 3300.0], zeta=[0.03, 0.03],
                          gain=[0.5, 0.5]),
              defect_model=dict(profile="edge", contact_share=0.6))
CASES = {"default": DEFAULT, "housing": HOUSED}


def raw_output(case: dict) -> tuple[np.ndarray, np.ndarray]:
    """The kernel's oversampled output of ``case`` and its (accepted, rejected) counters."""
    cfg = _recording(None, case)
    prep = prepare(cfg)
    _, codes = prep.channel_codes()
    t_first, dt_int, n_int, _, _ = _timing(cfg)
    raw = np.empty((codes.shape[0], n_int))
    counters = np.zeros(2, dtype=np.int64)
    status = K.simulate_one(prep.params, prep.y0, t_first, dt_int, codes,
                            integrator_settings(cfg.integrator), raw, counters)
    assert status == K.OK
    return raw, counters


def main():
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else (
        Path(__file__).resolve().parents[1] / "tests" / "golden" / "kernel_ref.npz")
    arrays = {}
    for name, case in CASES.items():
        raw, counters = raw_output(case)
        arrays[f"{name}_raw"] = raw
        arrays[f"{name}_counters"] = counters
        arrays[f"{name}_signals"] = simulate(**case).signals
    np.savez_compressed(out, **arrays)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
