# The default rotor of MODEL.md section 2: a motorised spindle of the paper's size.
# The paper gives no values; these are the project's. SI units: kg, N/m, N s/m, m/s^2.
defaults:
  - base_rotor
  - _self_
masses_kg: [1.5, 2.0, 4.0, 1.5, 1.0]
k12: 1.0e8
k23: 1.0e8
k34: 1.0e8
k45: 1.0e8
c12: 600.0
c23: 600.0
c34: 600.0
c45: 600.0
c_n: 500.0
e_um: 5.0
g: 9.81
front_bearing: 7012C   # node 2, a name from conf/bearing/, a YAML path or a mapping
rear_bearing: 7009C    # node 4
defect_bearing: rear   # which bearing carries the defective ball: front or rear
series: harris         # harris, or paper_eq3 for the paper's eq. 3 as printed
