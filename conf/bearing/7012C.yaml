# Front bearing of the paper's test rig (paper table 1), healthy by default.
# The paper gives no ball count or groove conformities: Z, f_i and f_o are the project's choices (docs/model.md section 3).
defaults:
  - base_bearing
  - _self_
name: 7012C
bore_mm: 60.0
inner_raceway_mm: 65.2
ball_mm: 9.6
outer_mm: 95.0
outer_raceway_mm: 85.7
contact_angle_deg: 15.0
n_balls: 19
f_i: 0.52
f_o: 0.53
