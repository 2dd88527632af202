# brsbench-bifurcation out_dir=results/bifurcation   (coarse: speeds.n=50 revolutions=200)
# The paper's figure 3: Poincare sections (one displacement sample per shaft revolution, at
# shaft angle 0) over a grid of speeds (default 1,000-50,000 rpm every 500 rpm), the motion
# class of each speed, and the diagram. Writes sections.parquet, motion.csv, motion.md,
# bifurcation.png and config.yaml. Every key, its default and its range:
# brsbench.config.BifurcationConfig.
defaults:
  - base_bifurcation
  - rotor: default
  - integrator: dopri5
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

hydra:
  run:
    dir: .
  output_subdir: null
  job:
    chdir: false
