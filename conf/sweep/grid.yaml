# brsbench-generate sweep=grid 'sweep.speed_rpm=[4000,6000]' 'sweep.defect_mm=[0,0.15,0.3,0.6]' out_dir=data/grid
# Every combination of the listed values, each simulated `replicates` times with fresh phases.
defaults:
  - base_sweep
  - _self_
speed_rpm: [4000.0]
defect_mm: [0.0, 0.15, 0.3, 0.6]
clearance_um: [1.0]
snr_db: [.inf]
drawn: []
draw: lhs
n_draws: 0
replicates: 1
