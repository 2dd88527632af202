# Rear bearing of the paper's test rig (paper table 1), the one with the ball defect by default.
# The paper gives no ball count or groove conformities: Z, f_i and f_o are the project's choices (docs/model.md section 3).
defaults:
  - base_bearing
  - _self_
name: 7009C
bore_mm: 45.0
inner_raceway_mm: 51.3
ball_mm: 8.7
outer_mm: 75.0
outer_raceway_mm: 68.8
contact_angle_deg: 15.0
n_balls: 17
f_i: 0.52
f_o: 0.53
