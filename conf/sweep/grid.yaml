# brsbench-generate sweep=grid 'sweep.speed_rpm=[4000,6000]' 'sweep.defect_mm=[0,0.15,0.3,0.6]' out_dir=data/grid
# Every combination of the listed values, each simulated `replicates` times with fresh phases
# (the defaults of brsbench.config.SweepConfig: 4000 rpm, healthy and 0.15/0.3/0.6 mm, 1 um).
defaults:
  - base_sweep
  - _self_
