# @package _global_
# brsbench-generate dataset=cwru_history background_dir=data/cwru_real out_dir=data/cwru_history
# The cwru preset on the target's healthy history (README "Training on your machine's healthy
# history", docs/model.md section 15): every row a real healthy window of background_dir (an
# import by brsbench-import at 12 kHz in 2048-sample windows on acc_yh4), a defective row plus
# the simulated defect's contribution at the sensor (the defective run minus the same seed's
# healthy run) times a severity drawn log-uniformly in background_severity. On CWRU the only
# healthy recording is 97 (5 s at 48 kHz, 12 kHz after the import: 29 windows): its first 14
# windows are the history, its last 15 stay for the test.
# The chain's additive parts (background, tones) are not simulated: the real windows carry
# them, so the randomised keys are the cwru preset's less those; the gain and the roll-off
# stay. 130 simulations (10 draws x healthy, 4 ball, 4 inner, 4 outer); the 120 defective
# ones run twice (with and without their defect), the 10 healthy ones not at all.
defaults:
  - cwru
  - _self_
name: cwru_history
sweep:
  n_draws: 10
background_fraction: 0.5
background_severity: [0.5, 2.0]
randomize:
  - {key: rotor.front_housing.freq_x_hz, low: 500.0, high: 6000.0}
  - {key: rotor.front_housing.freq_y_hz, low: 500.0, high: 6000.0}
  - {key: rotor.rear_housing.freq_x_hz, low: 500.0, high: 6000.0}
  - {key: rotor.rear_housing.freq_y_hz, low: 500.0, high: 6000.0}
  - {key: rotor.front_housing.zeta_x, low: 0.005, high: 0.1, scale: log, group: damping}
  - {key: rotor.front_housing.zeta_y, low: 0.005, high: 0.1, scale: log, group: damping}
  - {key: rotor.rear_housing.zeta_x, low: 0.005, high: 0.1, scale: log, group: damping}
  - {key: rotor.rear_housing.zeta_y, low: 0.005, high: 0.1, scale: log, group: damping}
  - {key: "sensor.freq_hz[0]", low: 500.0, high: 6000.0}
  - {key: "sensor.freq_hz[1]", low: 500.0, high: 6000.0}
  - {key: "sensor.zeta[0]", low: 0.005, high: 0.1, scale: log, group: damping}
  - {key: "sensor.zeta[1]", low: 0.005, high: 0.1, scale: log, group: damping}
  - {key: "sensor.gain[0]", low: 0.2, high: 1.5}
  - {key: "sensor.gain[1]", low: 0.2, high: 1.5}
  - {key: rotor.ball_size_um, low: 0.05, high: 0.5, scale: log}
  - {key: defect_model.contact_share, low: 0.05, high: 1.0, scale: log}
  - {key: defect_model.roughness_um, low: 0.5, high: 5.0}
  - {key: defect_model.roughness_corr_um, low: 10.0, high: 100.0}
  - {key: defect_model.jitter_pct, low: 0.5, high: 2.0}
  - {key: measurement.gain_db, low: -3.0, high: 3.0}
  - {key: measurement.rolloff_hz, low: 3000.0, high: 6000.0}
  - {key: "rotor.load_modulation[0]", low: 0.0, high: 0.19}
  - {key: "rotor.load_modulation[1]", low: 0.0, high: 0.19}
  - {key: "rotor.load_modulation[2]", low: 0.0, high: 0.19}
  - {key: "rotor.load_modulation[3]", low: 0.0, high: 0.19}
shard:
  count: 4
