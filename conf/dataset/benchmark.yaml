# @package _global_
# brsbench-generate -m dataset=benchmark out_dir=<path or URI> 'shard.index=range(0,64)' hydra/launcher=submitit_slurm
# The leaderboard's sweep, made for a cluster: 2,000 simulations (250 Latin-hypercube draws of
# speed and clearance x 8 defect sizes), written at the WDCNN noise protocol's SNRs (-4 to 10 dB
# in 2 dB steps) and clean: 216,000 windows, about 3.5 GB, in 64 shards.
name: benchmark
duration_s: 0.96
defaults:
  - override /sweep: lhs
  - override /noise: realistic
sweep:
  speed_rpm: [1000.0, 11000.0]
  defect_mm: [0.0, 0.05, 0.1, 0.15, 0.2, 0.3, 0.45, 0.6]
  clearance_um: [0.0, 5.0]
  snr_db: [.inf, 10.0, 8.0, 6.0, 4.0, 2.0, 0.0, -2.0, -4.0]
  drawn: [speed_rpm, clearance_um]
  draw: lhs
  n_draws: 250
  replicates: 1
shard:
  count: 64
