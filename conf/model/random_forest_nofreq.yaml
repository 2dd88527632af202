# brsbench-bench model=random_forest_nofreq data_dir=data/small
# The random forest without the speed-derived envelope lines: time statistics and band
# energies only, the side information a CNN gets (none).
name: random_forest_nofreq
estimator:
  _target_: brsbench.models.classical.on_features
  scale: false
  frequencies: false
  classifier:
    _target_: sklearn.ensemble.RandomForestClassifier
    n_estimators: 300
    n_jobs: 1
