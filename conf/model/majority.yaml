# brsbench-bench model=majority data_dir=data/small
# Baseline: the most frequent training class.
name: majority
estimator:
  _target_: brsbench.models.classical.make_majority
