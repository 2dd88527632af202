# Fixed-step classical Runge-Kutta, the reference mode: `substeps` steps per internal sample
# interval (1 / (oversample * sample_rate_hz)), each split at the defect-window edges.
defaults:
  - base_integrator
  - _self_
method: rk4
rtol: 1.0e-8
atol_disp_m: 1.0e-12
atol_vel_m_s: 1.0e-9
substeps: 2
max_steps: 100000000
