# Adaptive Dormand-Prince 5(4) with dense output; steps land on the defect-window edges.
# Tolerances chosen so that halving them moves the acceleration RMS and the envelope amplitude
# at fb by under 1 % from 1,000 to 50,000 rpm (tests/generator/test_convergence.py).
defaults:
  - base_integrator
  - _self_
method: dopri5
rtol: 1.0e-8
atol_disp_m: 1.0e-12
atol_vel_m_s: 1.0e-9
substeps: 2
max_steps: 100000000
