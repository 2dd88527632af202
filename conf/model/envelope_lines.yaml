# brsbench-bench model=envelope_lines data_dir=data/cwru
# Logistic regression on the envelope lines at fs, fc, fb (2 BSF), BPFO and BPFI, each over
# its own neighbourhood: which of the bearing's lines stands out, and nothing else of the
# window (its level, impulsiveness and spectrum are the machine's structure's as much as
# the fault's).
name: envelope_lines
estimator:
  _target_: brsbench.models.classical.make_envelope_lines
