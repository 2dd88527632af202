# brsbench-bench model=wdcnn_selftrain split=sim2real split.test_dir=data/cwru_real data_dir=data/cwru
# WDCNN with self-training on confident, class-balanced pseudo-labels (as Zou et al. 2018,
# "Domain adaptation for semantic segmentation via class-balanced self-training", ECCV):
# trained as wdcnn, then for each round the unlabelled real windows whose largest probability
# is at least the threshold are labelled by the model's own prediction (each predicted class
# capped at the count of the least represented one), and it trains a few epochs more on the
# synthetic windows and those. No real label is read; each round's epoch is chosen on the
# synthetic validation set, and a round is kept only where it beats the validation so far.
defaults:
  - wdcnn
  - _self_
name: wdcnn_selftrain
estimator:
  adaptation: self_training
  self_training_threshold: 0.9
  self_training_rounds: 2
  self_training_epochs: 3
  self_training_max_per_class: null
