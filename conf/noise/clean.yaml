# brsbench-generate noise=clean out_dir=data/clean
# No realism: every simulation runs at its nominal speed with pure rolling.
defaults:
  - base_noise
  - _self_
speed_fluctuation_pct: 0.0
slip_pct: 0.0
