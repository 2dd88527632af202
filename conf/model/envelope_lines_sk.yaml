# brsbench-bench model=envelope_lines_sk data_dir=data/cwru
# The five-line model (envelope_lines) with the envelope taken, for each window, in the band
# of the fast kurtogram's tree (levels 1-3) that rings most impulsively (largest spectral
# kurtosis; Antoni 2007): the resonance a defect excites, wherever a machine puts it, in
# place of one fixed band (docs/model.md section 19).
name: envelope_lines_sk
estimator:
  _target_: brsbench.models.classical.make_envelope_lines
  band: kurtogram
