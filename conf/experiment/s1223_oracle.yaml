# @package _global_
# The S1223 rear wing (conf/wing/s1223.yaml) set by the oracle (QSS only, as the circuits' laps are): the best
# alpha and flap at every node within the actuators' position limits, the bound on any controller's gain.
defaults:
  - override /model: s1223
  - override /controller: oracle
  # nothing to decide with a model: the controller is given the plant's table (the S1223's; it never queries it)
  - override /aero: xfoil_table
  - override /wing: s1223

experiment_name: s1223_oracle
iteration: "s1223"
