# brsbench-bench split=clearance_shift data_dir=data/small
# The largest quarter of clearances unseen in training.
name: clearance_shift
fractions: [0.6, 0.2, 0.2]
