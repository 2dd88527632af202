# SKF 6203-2RS JEM deep-groove ball bearing, the CWRU rig's fan-end bearing.
# Geometry as CWRU publishes it (0.2656 in balls, 1.122 in pitch, 8 balls); groove conformities are the project's defaults (docs/model.md section 3).
defaults:
  - base_bearing
  - _self_
name: "6203"
bore_mm: 17.0
outer_mm: 40.0
ball_mm: 6.746
pitch_mm: 28.5
contact_angle_deg: 0.0
n_balls: 8
f_i: 0.52
f_o: 0.53
