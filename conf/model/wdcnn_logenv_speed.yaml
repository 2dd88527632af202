# brsbench-bench model=wdcnn_logenv_speed data_dir=data/small
# wdcnn_logenv with the shaft speed as one more input channel: the side information the
# feature models read as their characteristic frequencies.
defaults:
  - wdcnn_logenv
  - _self_
name: wdcnn_logenv_speed
estimator:
  speed_input: true
