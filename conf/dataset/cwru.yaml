# @package _global_
# brsbench-generate dataset=cwru out_dir=data/cwru
# The CWRU drive-end conditions (../shared/data/cwru/PROVENANCE.md, README "The CWRU rig"):
# the cwru rotor, the sensor on the drive-end housing at 12 o'clock (acc_yh4) through a mount
# of two modes, coloured background noise, shaft and line tones, a gain error and the
# acquisition's roll-off, at 12 kHz in 2048-sample windows; healthy bearings, and ball,
# inner-race and outer-race defects of CWRU's four widths (0.007-0.028 in), the size task's
# classes the real ones. The defect is the rough profile (docs/model.md section 14): eq. 1's
# pit seen through the Hertz contact's width, a rough floor, jittered passes, and the ball's
# wandering spin axis. What the rig's description leaves open is drawn per simulation
# (randomize, one label column each), over ranges argued from physics, never from the real
# records (README "The CWRU rig" says which real statistics the ranges were checked against):
# - housing and mount frequencies over the whole band a 12 kHz record holds (0.5-6 kHz):
#   where a machine's structural resonances sit is unknown to its user;
# - damping ratios from welded steel (0.5-1 %) through bolted joints (1-2 %) to magnetic
#   mounts (up to 10 %), log-uniform over 0.5-10 % (scale: log): a damping ratio is known
#   to within a factor, not a difference, so each factor of the range is as likely as any
#   other (the uniform draw over 1-10 % it replaces put 84 % of the rigs above 2.4 %); and
#   drawn as one (group: damping) for the housings' and the mount's modes: a built-up
#   structure's damping is its joints', and one rig's joints are of one make, so its modes
#   are damped alike (docs/model.md section 18);
# - the floor's roughness 0.5-5 um RMS over 10-100 um (EDM surfaces: Ra 1-6 um, craters of
#   tens of um; docs/model.md section 14);
# - the pass jitter 0.5-2 % (random slip of 1-2 %, Randall and Antoni 2011);
# - the share of passes that find the race 0.05-1, log-uniform: a point of the ball lies in
#   the contact track (the ellipse's major half-axis a either side of the rolling great
#   circle) for a share (a + L/2)/(Dw/2) of spin-axis directions, 0.11-0.19 on this rotor's
#   6205 (a = 0.34-0.40 mm at its ball loads of about 30 N), near the range's geometric
#   centre (0.22); the wander need not visit directions evenly, and a steady spin axis that
#   holds the defect on the rolling circle meets the race on every pass (1: eq. 1's own
#   assumption) (docs/model.md section 14);
# - the test bearing's balls' sizes spread by 0.05-0.5 um RMS, log-uniform: lots of ISO
#   3290-1 grades G3 to G40 (lot diameter variation 0.13-2 um, an RMS of a twelfth's root
#   of it; docs/model.md section 17);
# - the roll-off's corner between a quarter and a half of the sampling rate, its order held at
#   4 (an accelerometer's usable band and a DAQ's anti-alias filter; CWRU documents neither);
# - background, shaft and line tones and gain as before (levels of a running induction motor
#   rig); one more tone anywhere in 2-6 kHz up to 1 m/s^2 (a machine's tones, from its
#   electrical and mechanical sources, are as strong as its background or stronger),
#   amplitude-modulated at twice the line frequency (an electrical machine's tones come from
#   magnetic forces that go with the flux squared): three sideband pairs 120 Hz apart, pair k
#   at r^k of the tone, r drawn over 0-0.34 (from a pure tone to the deepest modulation whose
#   factor, a square's, never goes negative: 2 (r + r^2 + r^3) <= 1; docs/model.md section 13);
# - the share of the background's power that comes through the structure, 0-1: a running
#   machine's broadband vibration is mostly forces inside it that reach the sensor through the
#   housing's mode and the mount as a defect's do, the rest (electrical noise, other paths)
#   is taken to arrive as it is, and which part dominates on a given machine its user does
#   not know (docs/model.md section 13);
# - the background's level modulated at the shaft's first two harmonics, depths 0-0.5 each:
#   a rotating machine's vibration is cyclostationary with the shaft's period (a load that
#   turns with it, an unbalance's once per turn, a misaligned coupling's twice, varies what
#   the structure carries and the bearings pass on), and how strongly on a given machine its
#   user does not know: from none to the deepest pair whose factor, 1 + m1 cos + m2 cos,
#   never goes negative (m1 + m2 <= 1; docs/model.md section 13);
# - the rotor's load swinging at the shaft's first four harmonics, depths 0-0.19 each: a
#   running rotor carries loads that come back with every turn (a coupling's misalignment
#   reaction at twice the shaft speed and its harmonics, a bent shaft's or an eccentric
#   coupling's once per turn; Piotrowski, Shaft Alignment Handbook, 2007), and how strongly
#   on a given machine its user does not know: from a constant weight to the deepest set
#   that never lifts the rotor off its bearings' load zone (the bearings pass harmonic h on
#   at up to 1.05 / 1.14 / 1.17 / 1.38 times on the softest housings drawn, 500 Hz, at
#   1,800 rpm, and the unbalance takes 6 % of the weight: 0.19 x 4.74 + 0.06 = 0.96;
#   docs/model.md section 20, tests/generator/test_load_modulation.py).
# 1,300 simulations of 1.7 s (100 draws x healthy, 4 ball, 4 inner, 4 outer): 13,000 windows.
defaults:
  - override /rotor: cwru
name: cwru
duration_s: 1.7067
settle_s: 0.2
sample_rate_hz: 12000.0
oversample: 4
window: 2048
channels: [acc_yh4]
sweep:
  speed_rpm: [1720.0, 1800.0]
  defect_mm: [0.0, 0.1778, 0.3556, 0.5334, 0.7112]
  defect_location: [ball, inner, outer]
  clearance_um: [2.0, 12.0]
  snr_db: [.inf]
  drawn: [speed_rpm, clearance_um]
  draw: lhs
  n_draws: 100
  replicates: 1
noise:
  slip_pct: 2.0
rotor:
  load_modulation: [0.0, 0.0, 0.0, 0.0]
sensor:
  channel: acc_yh4
  direct: 1.0
  freq_hz: [2800.0, 3300.0]
  zeta: [0.03, 0.03]
  gain: [0.5, 0.5]
defect_model:
  profile: rough
  contact_share: 0.3
  wander_hz: 2.0
  roughness_um: 1.0
  roughness_corr_um: 50.0
  jitter_pct: 1.0
measurement:
  background_rms: 0.5
  background_alpha: 1.0
  background_shaft_modulation: [0.1, 0.1]
  background_low_hz: 20.0
  shaft_harmonics: 4
  shaft_tone_rms: 0.05
  line_hz: 60.0
  line_harmonics: 3
  line_tone_rms: 0.03
  tones_hz: [4000.0]
  tones_rms: [0.05]
  tones_sidebands: 3
  tones_sideband_ratio: 0.2
  rolloff_hz: 4500.0
  rolloff_order: 4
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
shard:
  count: 8
