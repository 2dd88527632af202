# brsbench-bench split=speed_shift data_dir=data/small
# The highest quarter of speeds unseen in training.
name: speed_shift
fractions: [0.6, 0.2, 0.2]
