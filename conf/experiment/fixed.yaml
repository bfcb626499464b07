# @package _global_
# Baseline: wing fixed in its high-downforce position (no active aero; the ROM is unused).
defaults:
  - override /model: iteration2
  - override /controller: fixed
  # nothing to decide with a model: the controller is given the plant's table (it never queries it)
  - override /aero: xfoil_table

experiment_name: fixed
iteration: "baseline"
