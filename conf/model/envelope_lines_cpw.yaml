# brsbench-bench model=envelope_lines_cpw data_dir=data/cwru
# The five-line model (envelope_lines) on pre-whitened windows (cepstral pre-whitening: every
# Fourier coefficient scaled to unit modulus; Sawalhi & Randall 2011, Borghesani et al. 2013):
# the machine's transfer path, its resonances, no longer weigh the envelope's band; what a
# defect's pulses keep is their timing (docs/model.md section 19).
name: envelope_lines_cpw
estimator:
  _target_: brsbench.models.classical.make_envelope_lines
  whiten: true
