# The default rotor of docs/model.md section 2: a motorised spindle of the paper's size (the
# paper gives no values; these are the project's). Its values are the defaults of
# brsbench.config.RotorConfig, the one place they are written; a preset for another rig
# overrides them here (SI units: kg, N/m, N s/m, m/s^2).
defaults:
  - base_rotor
  - _self_
