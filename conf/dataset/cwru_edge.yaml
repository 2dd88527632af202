# @package _global_
# brsbench-generate dataset=cwru_edge out_dir=data/cwru_edge
# The cwru preset as it was before the rough defect and race defects (docs/model.md section
# 14), kept so that scripts/compare_real.py shows before and after, and so that the board
# results made with it can be reproduced: ball defects only, the edge profile, housing and
# mount frequencies drawn over 2-5 kHz, no roll-off.
# The CWRU drive-end conditions (../shared/data/cwru/PROVENANCE.md, README "The CWRU rig"):
# the cwru rotor, the sensor on the drive-end housing at 12 o'clock (acc_yh4) through a mount
# of two modes, the edge-impact defect with a wandering spin axis, coloured background noise,
# shaft and line tones and a gain error, at 12 kHz in 2048-sample windows. What the rig's
# description leaves open is drawn per simulation (randomize, one label column each).
# Speed and clearance are drawn; the defect widths are healthy and CWRU's four
# (0.007-0.028 in), so that the size task's classes are the real ones.
# 500 simulations of 1.7 s: 5,000 windows, about 40 s on two cores.
defaults:
  - override /rotor: cwru
name: cwru_edge
duration_s: 1.7067
settle_s: 0.2
sample_rate_hz: 12000.0
oversample: 4
window: 2048
channels: [acc_yh4]
sweep:
  speed_rpm: [1720.0, 1800.0]
  defect_mm: [0.0, 0.1778, 0.3556, 0.5334, 0.7112]
  clearance_um: [2.0, 12.0]
  snr_db: [.inf]
  drawn: [speed_rpm, clearance_um]
  draw: lhs
  n_draws: 100
  replicates: 1
noise:
  slip_pct: 2.0
sensor:
  channel: acc_yh4
  direct: 1.0
  freq_hz: [2800.0, 3300.0]
  zeta: [0.03, 0.03]
  gain: [0.5, 0.5]
defect_model:
  profile: edge
  exit_fraction: 0.5
  contact_share: 0.6
  wander_hz: 2.0
measurement:
  background_rms: 0.5
  background_alpha: 1.0
  background_low_hz: 20.0
  shaft_harmonics: 4
  shaft_tone_rms: 0.05
  line_hz: 60.0
  line_harmonics: 3
  line_tone_rms: 0.03
  tones_hz: [4000.0]
  tones_rms: [0.05]
randomize:
  - {key: rotor.front_housing.freq_x_hz, low: 2000.0, high: 5000.0}
  - {key: rotor.front_housing.freq_y_hz, low: 2000.0, high: 5000.0}
  - {key: rotor.rear_housing.freq_x_hz, low: 2000.0, high: 5000.0}
  - {key: rotor.rear_housing.freq_y_hz, low: 2000.0, high: 5000.0}
  - {key: rotor.rear_housing.zeta_x, low: 0.02, high: 0.1}
  - {key: rotor.rear_housing.zeta_y, low: 0.02, high: 0.1}
  - {key: "sensor.freq_hz[0]", low: 2000.0, high: 5000.0}
  - {key: "sensor.freq_hz[1]", low: 2000.0, high: 5000.0}
  - {key: "sensor.zeta[0]", low: 0.01, high: 0.08}
  - {key: "sensor.zeta[1]", low: 0.01, high: 0.08}
  - {key: "sensor.gain[0]", low: 0.2, high: 1.5}
  - {key: "sensor.gain[1]", low: 0.2, high: 1.5}
  - {key: defect_model.contact_share, low: 0.2, high: 1.0}
  - {key: measurement.background_rms, low: 0.2, high: 1.0}
  - {key: measurement.background_alpha, low: 0.0, high: 2.0}
  - {key: measurement.shaft_tone_rms, low: 0.0, high: 0.2}
  - {key: measurement.line_tone_rms, low: 0.0, high: 0.1}
  - {key: "measurement.tones_hz[0]", low: 2000.0, high: 6000.0}
  - {key: "measurement.tones_rms[0]", low: 0.0, high: 0.3}
  - {key: measurement.gain_db, low: -3.0, high: 3.0}
shard:
  count: 8
