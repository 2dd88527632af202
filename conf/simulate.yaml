# brsbench-simulate speed_rpm=4000 defect_mm=0.3 clearance_um=1.0
# One case of the bearing-rotor model, summarised against the bearing's characteristic
# frequencies; `out=record.npz` also saves the signals.
defaults:
  - base_simulate_app
  - rotor: default
  - integrator: dopri5
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none
speed_rpm: 4000.0
defect_mm: 0.3
clearance_um: 1.0
snr_db: .inf
seed: 0
duration_s: 1.0
settle_s: 0.2
sample_rate_hz: 25600.0
oversample: 4
channels: [acc_x4, acc_y4]
out: null

hydra:
  run:
    dir: .
  output_subdir: null
  job:
    chdir: false
