"""The tiny preset's sweep, written from Python: 8 simulations, 2 windows each, 2 SNRs."""

from brsbench.datasets import write_dataset

TINY = dict(name="tiny", duration_s=0.16, settle_s=0.05, progress=False,
            sweep={"speed_rpm": [4000.0, 6000.0], "defect_mm": [0.0, 0.15, 0.3, 0.6],
                   "clearance_um": [1.0], "snr_db": [float("inf"), 0.0]},
            shard={"count": 2})


def tiny(out_dir, **overrides):
    """Write the tiny sweep to out_dir (a path or URI), with config overrides."""
    return write_dataset(out_dir=str(out_dir), **{**TINY, **overrides})
