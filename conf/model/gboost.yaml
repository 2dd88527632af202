# brsbench-bench model=gboost data_dir=data/small
# Features -> histogram gradient boosting, 200 iterations.
name: gboost
estimator:
  _target_: brsbench.models.classical.make_gboost
  max_iter: 200
