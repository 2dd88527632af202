# @package _global_
# brsbench-generate dataset=small out_dir=data/small
# The README's main job: 120 simulations of 0.96 s (12 windows each) over speed, defect size and
# clearance, each written at five SNRs: 7,200 windows (113 MiB), about 10 s on two cores.
name: small
duration_s: 0.96
sweep:
  speed_rpm: [2000.0, 3000.0, 4000.0, 5000.0, 6000.0, 8000.0]
  defect_mm: [0.0, 0.1, 0.15, 0.3, 0.6]
  clearance_um: [0.5, 1.0, 2.0, 4.0]
  snr_db: [.inf, 10.0, 4.0, 0.0, -4.0]
  drawn: []
  replicates: 1
shard:
  count: 8
