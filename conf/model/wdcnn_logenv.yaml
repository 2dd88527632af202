# brsbench-bench model=wdcnn_logenv data_dir=data/small
# wdcnn with the benchmark's recipe, chosen on validation data: the log band-pass envelope as
# input, class-weighted loss, a cosine schedule over a fixed 40 epochs, the epoch of the best
# validation macro-F1 kept, random circular shifts (README, "Benchmark").
defaults:
  - wdcnn
  - _self_
name: wdcnn_logenv
estimator:
  representation: log_envelope
  class_weight: balanced
  schedule: cosine
  epochs: 40
  patience: null
  select: val_macro_f1
  shift: true
