# brsbench-bench model=envelope_rule data_dir=data/small
# Baseline: the physics rule, thresholds on the envelope line at fb over its floor.
name: envelope_rule
estimator:
  _target_: brsbench.models.classical.make_envelope_rule
