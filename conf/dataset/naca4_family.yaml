# A wider NACA 4-digit design space for later work: camber 0-6 %, camber position 0.2-0.6, thickness 9-18 %,
# Re 2e5-3e6. 24 Latin-hypercube sections (snapped to the digit grid) plus the paper's four, x 5 Re x 41 angles:
# ~5700 points, about 3 CPU-minutes of XFOIL (~1.5 min on 2 cores); aerorom-data prints the estimate first.
defaults:
  - paper
  - _self_

name: naca4_family
airfoils: [NACA0012, NACA1212, NACA2412, NACA4412]
family:
  n_airfoils: 24
  camber: [0.0, 0.06]
  camber_pos: [0.2, 0.6]
  thickness: [0.09, 0.18]
  seed: 0
re: [200000.0, 500000.0, 1000000.0, 2000000.0, 3000000.0]
test_re: [1000000.0]
