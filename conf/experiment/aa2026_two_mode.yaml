# @package _global_
# The 2026 car (conf/vehicle/f1_2026.yaml: front and rear flapped S1223 wings), the 2026 rule: Corner Mode, and
# Straight Mode (both flaps at their low-drag stops) in zones.
defaults:
  - override /model: s1223
  - override /controller: two_mode
  # nothing to decide with a model: given the plant's table (the S1223's; two_mode never queries it)
  - override /aero: xfoil_table
  - override /wing: s1223
  - override /vehicle: f1_2026

experiment_name: aa2026_two_mode
iteration: "2026"
# its laps log into their own MLflow experiment (a multirun's parent decides where its children go: both keys)
tracking:
  experiment_name: active_aero_2026
  sweep_experiment_name: active_aero_2026
