# @package _global_
# The S1223 rear wing (conf/wing/s1223.yaml) as a DRS: the flap opens to its low-drag stop (-10 deg) where |kappa|
# stays below drs_kappa_open over drs_lookahead_m, alpha staying at 5 deg; elsewhere the fixed setting.
defaults:
  - override /model: s1223
  - override /controller: drs
  # nothing to decide with a model: the controller is given the plant's table (the S1223's; it never queries it)
  - override /aero: xfoil_table
  - override /wing: s1223

experiment_name: s1223_drs
iteration: "s1223"
