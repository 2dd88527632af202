# SKF 6205-2RS JEM deep-groove ball bearing, the CWRU test bearing (drive end).
# Geometry as CWRU publishes it; groove conformities are the project's defaults (docs/model.md section 3).
defaults:
  - base_bearing
  - _self_
name: "6205"
bore_mm: 25.0
outer_mm: 52.0
ball_mm: 7.94
pitch_mm: 39.04
contact_angle_deg: 0.0
n_balls: 9
f_i: 0.52
f_o: 0.53
