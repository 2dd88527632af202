# brsbench-bench split=iid data_dir=data/small
# Random simulations, stratified by defect size.
name: iid
fractions: [0.6, 0.2, 0.2]
