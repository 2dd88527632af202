# brsbench-generate sweep=random sweep.n_draws=64 out_dir=data/random
# Speed and clearance drawn independently and uniformly over their ranges, crossed with the defect grid.
defaults:
  - base_sweep
  - _self_
speed_rpm: [1000.0, 12000.0]
clearance_um: [0.0, 5.0]
drawn: [speed_rpm, clearance_um]
draw: random
n_draws: 32
