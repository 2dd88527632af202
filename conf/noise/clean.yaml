# brsbench-generate noise=clean out_dir=data/clean
# No realism: every simulation runs at its nominal speed with pure rolling (the defaults of
# brsbench.config.NoiseConfig).
defaults:
  - base_noise
  - _self_
