# brsbench-bench task=size data_dir=data/small
# The defect-size class, healthy included: accuracy, macro-F1, confusion, size MAE (mm).
name: size
