# brsbench-bench data_dir=data/small model=wdcnn task=detect split=iid seed=0
# The whole leaderboard: brsbench-bench -m data_dir=data/small 'model=glob(*)' 'split=glob(*,exclude=sim2real)' task=detect,size seed=0,1,2
defaults:
  - base_bench
  - _self_
  - model: random_forest
  - task: detect
  - split: iid
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none


hydra:
  run:
    dir: .
  output_subdir: null
  job:
    chdir: false
