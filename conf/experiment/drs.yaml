# @package _global_
# Baseline: DRS-style two-position wing (open on straights, closed in corners; the ROM is unused).
defaults:
  - override /model: iteration2
  - override /controller: drs
  # nothing to decide with a model: the controller is given the plant's table (it never queries it)
  - override /aero: xfoil_table

experiment_name: drs
iteration: "baseline"
