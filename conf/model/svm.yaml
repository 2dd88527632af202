# brsbench-bench model=svm data_dir=data/small
# Features -> standardised -> RBF support-vector machine (probabilities by Platt scaling).
name: svm
estimator:
  _target_: brsbench.models.classical.make_svm
  C: 10.0
