# brsbench-bench model=random_forest data_dir=data/small
# Time statistics, band energies and envelope lines -> random forest.
name: random_forest
estimator:
  _target_: brsbench.models.classical.make_random_forest
  n_estimators: 300
