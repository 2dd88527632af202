# brsbench-bench model=logreg data_dir=data/small
# Features -> standardised -> logistic regression.
name: logreg
estimator:
  _target_: brsbench.models.classical.make_logreg
  C: 1.0
