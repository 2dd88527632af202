# brsbench-bifurcation out_dir=results/bifurcation   (coarse: speeds.n=50 revolutions=200)
# The paper's figure 3: Poincare sections (one displacement sample per shaft revolution, at
# shaft angle 0) over a grid of speeds, the motion class of each speed, and the diagram.
# Writes sections.parquet, motion.csv, motion.md, bifurcation.png and config.yaml.
defaults:
  - base_bifurcation
  - rotor: default
  - integrator: dopri5
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

out_dir: ???
speeds:
  start_rpm: 1000.0
  stop_rpm: 50000.0
  n: 99                      # every 500 rpm
revolutions: 400             # section points per speed, after settling
settle_revolutions: 100      # settle for this many revolutions or settle_s, whichever is longer
settle_s: 0.2
points_per_revolution: 16    # samples per revolution: the orbit's size, the period test's scale
channels: [disp_x4, disp_y4] # the defective rear bearing's journal
defect_mm: 0.15              # the paper's defect
clearance_um: 1.0
seed: 0
max_period: 8
period_rtol: 1.0e-3          # period-n: x[k+n] within period_atol_m + period_rtol * orbit p-p
period_atol_m: 1.0e-11
lyapunov_revolutions: 100    # Benettin's method over this many revolutions (0: 0-1 test only)
lyapunov_d0_m: 1.0e-9
chaos_lyapunov: 0.01         # chaotic when the largest exponent exceeds this, per revolution
chaos_k: 0.5                 # the 0-1 test's threshold (reported; decides when no Lyapunov)
batch_size: 8
n_threads: null
progress: true

hydra:
  run:
    dir: .
  output_subdir: null
  job:
    chdir: false
