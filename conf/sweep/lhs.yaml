# brsbench-generate sweep=lhs sweep.n_draws=64 out_dir=data/lhs
# Speed and clearance drawn as a Latin hypercube over their ranges, crossed with the defect grid.
defaults:
  - base_sweep
  - _self_
speed_rpm: [1000.0, 12000.0]
clearance_um: [0.0, 5.0]
drawn: [speed_rpm, clearance_um]
n_draws: 32
