# @package _global_
# The S1223 rear wing (conf/wing/s1223.yaml) fixed at its reference setting (alpha 5 deg, flap 10 deg): the
# baseline of the S1223 laps.
defaults:
  - override /model: s1223
  - override /controller: fixed
  # nothing to decide with a model: the controller is given the plant's table (the S1223's; it never queries it)
  - override /aero: xfoil_table
  - override /wing: s1223

experiment_name: s1223_fixed
iteration: "s1223"
