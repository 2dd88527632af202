# brsbench-generate dataset=small out_dir=data/small   (or no preset: sweep=grid/lhs/random with sweep.* keys)
# A dataset of labelled windows in Parquet shards. One shard per job under a launcher:
#   brsbench-generate -m dataset=benchmark out_dir=s3://bucket/bench 'shard.index=range(0,64)' hydra/launcher=submitit_slurm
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

out_dir: ???
overwrite: false
seed: 0
window: 2048
batch_size: 8
n_threads: null
progress: true
stats: true      # write stats.json and the card's signal statistics when the dataset completes
shard:
  index: null
  count: 4

hydra:
  run:
    dir: .
  output_subdir: null
  job:
    chdir: false
