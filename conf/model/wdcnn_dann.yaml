# brsbench-bench model=wdcnn_dann split=sim2real split.test_dir=data/cwru_real data_dir=data/cwru
# WDCNN with DANN (Ganin & Lempitsky 2015, "Unsupervised domain adaptation by
# backpropagation", ICML; Ganin et al. 2016, JMLR 17(59)): a domain classifier (FC 100, ReLU)
# on the FC-100 features behind a gradient-reversal layer, synthetic batches against batches
# of the unlabelled real windows; the reversal is dann_weight x (2 / (1 + exp(-10 p)) - 1) at
# training progress p. The epoch is chosen on the synthetic validation set alone.
defaults:
  - wdcnn
  - _self_
name: wdcnn_dann
estimator:
  adaptation: dann
  dann_weight: 1.0
