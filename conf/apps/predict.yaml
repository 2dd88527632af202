# brsbench-predict model=results/cwru/detect/sim2real/random_forest/seed0.json data_dir=data/cwru_real out_dir=predictions/rf
# A saved model (brsbench-bench ... save_model=true) applied to any dataset of its rate,
# window and channels: per-window class probabilities and a per-recording summary. Every
# key: brsbench.config.PredictConfig (README, "Real recordings"). A torch model of a network of
# your own needs it named: module=mypkg.nets:TinyNet (a model folder never imports one).
defaults:
  - base_predict
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

hydra:
  run:
    dir: .
  output_subdir: null
  job:
    chdir: false
