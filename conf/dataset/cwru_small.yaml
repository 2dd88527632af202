# @package _global_
# brsbench-generate dataset=cwru_small out_dir=data/cwru_small
# The cwru preset at a twentieth of its size, for tests and the main job's sim-to-real track:
# 65 simulations (5 draws of speed and clearance, healthy and the four CWRU widths on the
# ball and both races), 650 windows, in well under a minute on two cores.
defaults:
  - cwru
  - _self_
name: cwru_small
sweep:
  n_draws: 5
shard:
  count: 2
