# Fixed-step classical Runge-Kutta, the reference mode: `substeps` steps per internal sample
# interval (1 / (oversample * sample_rate_hz)), each split at the defect-window edges.
defaults:
  - base_integrator
  - _self_
method: rk4
