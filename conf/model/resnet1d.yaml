# brsbench-bench model=resnet1d data_dir=data/small
# A 1D ResNet: strided stem, four stages of two residual blocks, global average pooling.
name: resnet1d
estimator:
  _target_: brsbench.models.training.TorchClassifier
  module: resnet1d
  epochs: 30
  batch_size: 64
  lr: 1.0e-3
  weight_decay: 1.0e-4
  patience: 5
  input_scale: dataset  # one scale for the whole dataset, as WDCNN (see the README's results)
