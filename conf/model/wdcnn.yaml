# brsbench-bench model=wdcnn data_dir=data/small
# WDCNN as published (wide first kernel 64/stride 16, five conv blocks, FC 100), Adam 1e-3.
name: wdcnn
estimator:
  _target_: brsbench.models.training.TorchClassifier
  module: wdcnn
  epochs: 30
  batch_size: 64
  lr: 1.0e-3
  weight_decay: 1.0e-4
  patience: 5
