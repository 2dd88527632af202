# brsbench-bench model=wdcnn_coral split=sim2real split.test_dir=data/cwru_real data_dir=data/cwru
# WDCNN with Deep CORAL (Sun & Saenko 2016, "Deep CORAL: correlation alignment for deep domain
# adaptation", ECCV workshops): cross-entropy on the synthetic batch plus coral_weight x
# ||C_s - C_t||_F^2 / (4 d^2) between the FC-100 feature covariances of the synthetic batch and
# a batch of the unlabelled real windows. The epoch is chosen on the synthetic validation set.
defaults:
  - wdcnn
  - _self_
name: wdcnn_coral
estimator:
  adaptation: coral
  coral_weight: 1.0
