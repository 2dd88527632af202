# @package _global_
# brsbench-generate dataset=cwru_fe_small out_dir=data/cwru_fe_small
# The cwru_fe preset at a twentieth of its size, for tests and a quick fan-end sim-to-real
# track: 20 simulations (5 draws of speed and clearance, healthy and the three fan-end
# widths), 200 windows.
defaults:
  - cwru_fe
  - _self_
name: cwru_fe_small
sweep:
  n_draws: 5
shard:
  count: 2
