# @package _global_
# brsbench-generate dataset=paper out_dir=data/paper
# The paper's conditions: the 7009C rear bearing with a 0.15, 0.3 or 0.6 mm ball defect (and
# healthy), at its 4000 and 6000 rpm and across its 1,000-50,000 rpm range, noise-free.
name: paper
duration_s: 0.96
rotor:
  rear_bearing: 7009C
  defect_bearing: rear
sweep:
  speed_rpm: [1000.0, 4000.0, 6000.0, 10000.0, 15000.0, 20000.0, 25000.0, 30000.0, 35000.0,
              40000.0, 45000.0, 50000.0]
  defect_mm: [0.0, 0.15, 0.3, 0.6]
  clearance_um: [1.0]
  snr_db: [.inf]
  drawn: []
  replicates: 2
shard:
  count: 8
