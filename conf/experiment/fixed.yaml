# @package _global_
# Baseline: wing fixed in its high-downforce position (no active aero; the ROM is unused).
defaults:
  - override /model: iteration2
  - override /controller: fixed

experiment_name: fixed
iteration: "baseline"
