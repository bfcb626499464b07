# The F1 car of vehicle=f1 (TUM's F1_Shanghai data: same axles, tyres and power unit) with the 2026 rules' two active
# wings: the rear wing of wing=s1223 and a flapped front wing of the same S1223 section (the section's XFOIL table is
# the plant of both, models/s1223 decides for both). Its laps are quasi-steady; it needs wing=s1223 (a flapped plant),
# which the aa2026_* experiments set. At the fixed setting (Corner Mode: rear alpha 5 deg / flap 10 deg, front main
# plane 5 deg / flap 10 deg) the car has f1's CdA 1.56 m^2, ClA 4.88 m^2 and front ClA 2.20 m^2 at 55 m/s, so its
# fixed-wing laps stay comparable with TUM's: the body gets what the two wings do not make there.
defaults:
  - f1
  - _self_

name: f1_2026
# A front wing in ground effect, nose to endplates (planform of its elements): at Corner Mode about 1.3 m^2 of the
# front axle's 2.2 m^2 ClA. Its chord gives Re 5e5-1.6e6 over 30-95 m/s, inside the section's table.
front_wing:
  area_m2: 0.9
  span_m: 1.8
  chord_m: 0.25
  span_efficiency: 1.5   # endplates and the ground raise the effective aspect ratio
front_alpha_deg: 5.0
reference_front_flap_deg: 10.0
