# brsbench-bench task=detect data_dir=data/small
# Healthy against defective: accuracy, macro-F1, AUROC.
name: detect
