# @package _global_
# The 2026 car (conf/vehicle/f1_2026.yaml: front and rear flapped S1223 wings), both flaps continuously, deciding with
# models/s1223, within the balance band.
defaults:
  - override /model: s1223
  - override /controller: predictive
  - override /aero: rom
  - override /wing: s1223
  - override /vehicle: f1_2026

# Both flaps on a finer grid of their reachable box (9 x 9, about 2 x 2 deg a period: the band's edge, where the
# low-drag settings the band allows lie, needs it) and drag weighed 30 instead of 20. Chosen on Sakhir, Catalunya and
# Budapest, the three circuits where the defaults (5 x 5, 20) gave the lowest share of the oracle's gain: mean 87.8 %
# -> 90.3 % (5 x 5 at w_drag 30: 88.6 %; 9 x 9 at 20: 89.5 %; w_drag 40 or 60, preview 0.5-1.2 s, kappa_ref 0.005 or
# 0.02 all lower).
controller:
  grid_flap: 9
  grid_front_flap: 9
  w_drag: 30.0

experiment_name: aa2026_predictive
iteration: "2026"
# its laps log into their own MLflow experiment (a multirun's parent decides where its children go: both keys)
tracking:
  experiment_name: active_aero_2026
  sweep_experiment_name: active_aero_2026
