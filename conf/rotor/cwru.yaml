# The CWRU bearing test stand (../shared/data/cwru/PROVENANCE.md; README "The CWRU rig"):
# a 2 hp Reliance Electric induction motor, horizontal, the fan end at node 2 (6203-2RS) and
# the drive end at node 4 (6205-2RS, the bearing with the seeded defect). CWRU publishes the
# bearings, the speeds and the sensor positions, not the rotor: the values below are
# estimates, with their reasoning, and the dataset preset `cwru` randomises what they leave
# open (housing and mount resonances, damping, clearance).
#   masses: a 2 hp, 1800 rpm TEFC motor of NEMA frame 145T weighs about 25-30 kg, its rotor
#     about 8 kg: fan and shaft stub 0.4 kg (node 1), the fan-end journal with its shaft
#     section 0.8 kg (2), rotor core and cage winding 5.0 kg (3), the drive-end journal
#     0.8 kg (4), shaft extension and coupling half 1.2 kg (5).
#   shaft: steel, E = 2.07e11 Pa. Between the bearings (span about 0.25 m) a 30 mm shaft
#     stiffened by the core: 48 EI / L^3 = 2.5e7 N/m at mid-span, so 2.5e7 N/m each side
#     (k23, k34) with the laminations' stiffening. Overhangs as cantilevers 3 EI / a^3: the
#     fan end 17 mm over 60 mm, 1.2e7 N/m (k12); the drive end 22 mm (the 7/8 in 145T shaft
#     extension) over 80 mm, 1.4e7 N/m (k45).
#   damping: light material damping of a solid shaft, 200 N s/m; bearing damping 300 N s/m.
#   unbalance: balance grade G6.3 at 1800 rpm gives e = 6.3 mm/s / w = 33 um; a motor
#     balanced to G2.5 has 13 um: 20 um.
#   housings: the motor's cast end bells, each about 2-2.5 kg at its bearing; their
#     frequencies and damping are unknown and drawn by the dataset preset (2-5 kHz).
defaults:
  - base_rotor
  - _self_
masses_kg: [0.4, 0.8, 5.0, 0.8, 1.2]
k12: 1.2e7
k23: 2.5e7
k34: 2.5e7
k45: 1.4e7
c12: 200.0
c23: 200.0
c34: 200.0
c45: 200.0
c_n: 300.0
e_um: 20.0
front_bearing: "6203"
rear_bearing: "6205"  # the defect is on the rear bearing (node 4) by default: the drive end
flexible_housings: true
front_housing:  # 2 kg, 3 kHz in x and damping ratios 0.05: the schema's defaults
  freq_y_hz: 3500.0
rear_housing:
  mass_kg: 2.5
  freq_x_hz: 2800.0
  freq_y_hz: 3300.0
