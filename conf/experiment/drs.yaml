# @package _global_
# Baseline: DRS-style two-position wing (open on straights, closed in corners; the ROM is unused).
defaults:
  - override /model: iteration2
  - override /controller: drs

experiment_name: drs
iteration: "baseline"
