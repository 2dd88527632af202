# brsbench-bench model=knn data_dir=data/small
# Features -> standardised -> 5 nearest neighbours.
name: knn
estimator:
  _target_: brsbench.models.classical.make_knn
  n_neighbors: 5
