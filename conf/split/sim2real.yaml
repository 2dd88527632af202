# brsbench-bench split=sim2real split.test_dir=data/cwru_real data_dir=data/cwru
# Train and validate on the synthetic dataset (its simulations split 80/20), test on every
# ball-task window of a real dataset imported by brsbench-import (race faults left out).
# target_part: which real windows a model that adapts (adabn, dann, coral, self_training) sees,
# unlabelled: "test", the test windows themselves (transductive); "first_half", the first half
# in time of each real recording (by window index), the run then scored on the second half.
name: sim2real
test_dir: ???
fractions: [0.8, 0.2, 0.0]
target_part: test
