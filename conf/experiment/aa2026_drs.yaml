# @package _global_
# The 2026 car (conf/vehicle/f1_2026.yaml: front and rear flapped S1223 wings), the pre-2026 rule: only the rear flap
# opens, to its low-drag stop, where no corner is near.
defaults:
  - override /model: s1223
  - override /controller: drs
  - override /aero: rom
  - override /wing: s1223
  - override /vehicle: f1_2026

experiment_name: aa2026_drs
iteration: "2026"
# its laps log into their own MLflow experiment (a multirun's parent decides where its children go: both keys)
tracking:
  experiment_name: active_aero_2026
  sweep_experiment_name: active_aero_2026
