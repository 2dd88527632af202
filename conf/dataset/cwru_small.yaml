# @package _global_
# brsbench-generate dataset=cwru_small out_dir=data/cwru_small
# The cwru preset at a tenth of its size, for tests and the main job's sim-to-real track:
# 25 simulations (5 draws of speed and clearance, healthy and the four CWRU widths), 250
# windows, in well under two minutes on two cores.
defaults:
  - cwru
  - _self_
name: cwru_small
sweep:
  n_draws: 5
shard:
  count: 2
