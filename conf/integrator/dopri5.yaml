# Adaptive Dormand-Prince 5(4) with dense output; steps land on the defect-window edges.
# The default integrator: its tolerances are those of brsbench.config.IntegratorConfig, chosen
# so that halving them moves the acceleration RMS and the envelope amplitude at fb by under
# 1 % from 1,000 to 50,000 rpm (tests/generator/test_convergence.py).
defaults:
  - base_integrator
  - _self_

