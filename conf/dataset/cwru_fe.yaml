# @package _global_
# brsbench-generate dataset=cwru_fe out_dir=data/cwru_fe
# The CWRU fan-end conditions: the cwru preset (conf/dataset/cwru.yaml, whose ranges and their
# arguments hold here unchanged) with the defect in the fan-end bearing, the 6203 at node 2
# (rotor.defect_bearing: front), and the sensor on the fan-end housing at 12 o'clock (acc_yh2,
# the vertical acceleration of the node-2 housing), as CWRU recorded the fan-end ball set
# 282-293 (../shared/data/cwru/PROVENANCE.md; its real import: brsbench-import source=cwru
# cwru_sensor=FE channel=acc_yh2 src_dir=../shared/data/cwru out_dir=data/cwru_fe_real).
# Mirrored from the drive-end preset: the damping group holds both housings' modes and the
# mount's (docs/model.md section 18). Ball defects only, healthy and CWRU's three
# fan-end widths (0.007, 0.014, 0.021 in; there is no 0.028 in fan-end file), so that the
# size task's classes are the real ones. The labels' lines are the 6203's (8 balls: 2BSF
# 3.987 fr, FTF 0.382 fr, as CWRU lists them). The contact share's range (0.05-1, log-uniform) is
# the drive-end preset's; the 6203's smaller balls under the fan end's lighter load give a
# narrower contact track, inside it.
# 400 simulations of 1.7 s (100 draws x healthy and 3 ball widths): 4,000 windows.
defaults:
  - cwru
  - _self_
name: cwru_fe
channels: [acc_yh2]
rotor:
  defect_bearing: front
sweep:
  defect_mm: [0.0, 0.1778, 0.3556, 0.5334]
  defect_location: [ball]
sensor:
  channel: acc_yh2
randomize:
  - {key: rotor.front_housing.freq_x_hz, low: 500.0, high: 6000.0}
  - {key: rotor.front_housing.freq_y_hz, low: 500.0, high: 6000.0}
  - {key: rotor.rear_housing.freq_x_hz, low: 500.0, high: 6000.0}
  - {key: rotor.rear_housing.freq_y_hz, low: 500.0, high: 6000.0}
  - {key: rotor.rear_housing.zeta_x, low: 0.005, high: 0.1, scale: log, group: damping}
  - {key: rotor.rear_housing.zeta_y, low: 0.005, high: 0.1, scale: log, group: damping}
  - {key: rotor.front_housing.zeta_x, low: 0.005, high: 0.1, scale: log, group: damping}
  - {key: rotor.front_housing.zeta_y, low: 0.005, high: 0.1, scale: log, group: damping}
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
  - {key: measurement.background_rms, low: 0.2, high: 1.0}
  - {key: measurement.background_alpha, low: 0.0, high: 2.0}
  - {key: measurement.shaft_tone_rms, low: 0.0, high: 0.2}
  - {key: measurement.line_tone_rms, low: 0.0, high: 0.1}
  - {key: "measurement.tones_hz[0]", low: 2000.0, high: 6000.0}
  - {key: "measurement.tones_rms[0]", low: 0.0, high: 1.0}
  - {key: measurement.tones_sideband_ratio, low: 0.0, high: 0.34}
  - {key: measurement.gain_db, low: -3.0, high: 3.0}
  - {key: measurement.rolloff_hz, low: 3000.0, high: 6000.0}
  - {key: measurement.background_structure_share, low: 0.0, high: 1.0}
  - {key: "measurement.background_shaft_modulation[0]", low: 0.0, high: 0.5}
  - {key: "measurement.background_shaft_modulation[1]", low: 0.0, high: 0.5}
  - {key: "rotor.load_modulation[0]", low: 0.0, high: 0.19}
  - {key: "rotor.load_modulation[1]", low: 0.0, high: 0.19}
  - {key: "rotor.load_modulation[2]", low: 0.0, high: 0.19}
  - {key: "rotor.load_modulation[3]", low: 0.0, high: 0.19}
