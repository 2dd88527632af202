# brsbench-bench model=envelope_rule_local data_dir=data/cwru
# Baseline: the physics rule on the envelope line at fb over its own neighbourhood (the
# median of the bins 3-10 away), not over the whole spectrum's median: a line's height,
# which a window's impulsiveness alone does not raise.
name: envelope_rule_local
estimator:
  _target_: brsbench.models.classical.make_envelope_rule
  floor: local
