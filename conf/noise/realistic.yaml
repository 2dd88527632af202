# brsbench-generate noise=realistic out_dir=data/realistic
# Each simulation's speed is off its nominal (labelled) value by up to 1 %, and its cage and
# balls slip by up to 2 %: the lines no longer sit exactly at the labelled frequencies.
defaults:
  - base_noise
  - _self_
speed_fluctuation_pct: 1.0
slip_pct: 2.0
