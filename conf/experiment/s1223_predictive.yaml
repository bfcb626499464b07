# @package _global_
# The S1223 rear wing (conf/wing/s1223.yaml) set by the predictive (preview) controller, alpha and flap, deciding
# with the flapped section's PI-ROM models/s1223.
defaults:
  - override /model: s1223
  - override /controller: predictive
  # the flapped section's PI-ROM decides (aero.model_dir: models/s1223, set by the wing); the plant is its XFOIL table
  - override /aero: rom
  - override /wing: s1223

experiment_name: s1223_predictive
iteration: "s1223"
