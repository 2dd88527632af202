# brsbench-simulate speed_rpm=4000 defect_mm=0.3 clearance_um=1.0
# One case of the bearing-rotor model, summarised against the bearing's characteristic
# frequencies; `out=record.npz` also saves the signals. Every key, its default and its range:
# brsbench.config.SimulateConfig (README, "Configuration keys").
defaults:
  - base_simulate_app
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
