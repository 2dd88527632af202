# brsbench-generate sweep=random sweep.n_draws=64 out_dir=data/random
# Speed and clearance drawn independently and uniformly over their ranges, crossed with the defect grid.
defaults:
  - base_sweep
  - _self_
speed_rpm: [1000.0, 12000.0]
defect_mm: [0.0, 0.15, 0.3, 0.6]
clearance_um: [0.0, 5.0]
snr_db: [.inf]
drawn: [speed_rpm, clearance_um]
draw: random
n_draws: 32
replicates: 1
