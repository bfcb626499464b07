# @package _global_
# The 2026 car (conf/vehicle/f1_2026.yaml: front and rear flapped S1223 wings), the best schedule of both flaps at
# every node within the position limits and the balance band (QSS).
defaults:
  - override /model: s1223
  - override /controller: oracle
  - override /aero: xfoil_table
  - override /wing: s1223
  - override /vehicle: f1_2026

experiment_name: aa2026_oracle
iteration: "2026"
# its laps log into their own MLflow experiment (a multirun's parent decides where its children go: both keys)
tracking:
  experiment_name: active_aero_2026
  sweep_experiment_name: active_aero_2026
