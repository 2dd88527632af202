# brsbench-bench split=size_shift task=detect data_dir=data/small
# Detection on smaller, unseen defects: train on the larger two thirds of the sizes.
name: size_shift
fractions: [0.6, 0.2, 0.2]
