# brsbench-bench model=rms_kurtosis data_dir=data/small
# The standing trivial baseline: logistic regression on log RMS and log kurtosis per channel.
name: rms_kurtosis
estimator:
  _target_: brsbench.models.classical.make_rms_kurtosis_logreg
