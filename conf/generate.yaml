# brsbench-generate dataset=small out_dir=data/small   (or no preset: sweep=grid/lhs/random with sweep.* keys)
# A dataset of labelled windows in Parquet shards. One shard per job under a launcher:
#   brsbench-generate -m dataset=benchmark out_dir=s3://bucket/bench 'shard.index=range(0,64)' hydra/launcher=submitit_slurm
# Every key, its default and its range: brsbench.config.GenerateConfig (README, "Datasets").
defaults:
  - base_generate
  - _self_
  - rotor: default
  - integrator: dopri5
  - sweep: grid
  - noise: clean
  - dataset: null
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

hydra:
  run:
    dir: .
  output_subdir: null
  job:
    chdir: false
