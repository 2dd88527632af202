# @package _global_
# brsbench-generate dataset=tiny out_dir=data/tiny
# For tests: 8 short simulations, 2 windows each, written clean and at 0 dB, in 2 shards.
name: tiny
duration_s: 0.16
settle_s: 0.05
sweep:
  speed_rpm: [4000.0, 6000.0]
  defect_mm: [0.0, 0.15, 0.3, 0.6]
  clearance_um: [1.0]
  snr_db: [.inf, 0.0]
  drawn: []
  replicates: 1
shard:
  count: 2
