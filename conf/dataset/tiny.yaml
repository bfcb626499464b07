# A few seconds of XFOIL for tests: 2 sections x 2 Reynolds numbers x 6 angles.
defaults:
  - paper
  - _self_

name: tiny
airfoils: [NACA0012, NACA2412]
re: [500000.0, 1000000.0]
alpha_min: -2.0
alpha_max: 8.0
alpha_step: 2.0
test_re: [1000000.0]
# one training Re only: val is a random whole polar (val_fraction), not a held-out Re as in paper
val_re: []
timeout_s: 30.0
