# brsbench-bench split=sim2real split.test_dir=data/cwru_real data_dir=data/cwru
# Train and validate on the synthetic dataset (its simulations split 80/20), test on every
# ball-task window of a real dataset imported by brsbench-import (race faults left out).
name: sim2real
test_dir: ???
fractions: [0.8, 0.2, 0.0]
