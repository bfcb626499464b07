# A wider NACA 4-digit design space for later work: camber 0-6 %, camber position 0.2-0.6, thickness 9-18 %,
# Re 2e5-3e6. 24 Latin-hypercube sections (snapped to the digit grid: 23 distinct) plus the paper's four,
# x 5 Re x 41 angles = 135 polars, 5535 points. aerorom-data prints its estimate first (~170 CPU-s). Measured here
# on the shared 2-core machine: 3.3 min wall (2 workers), 5248 usable points, 16 flagged outliers; one polar
# (NACA4209 at Re 2e5) hangs XFOIL and is killed by the 60 s timeout: tolerated below and reported missing.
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
# its test Re lies inside the training range (interpolation), so val stays a random hold-out of whole polars
val_re: []
max_failed_polars: 10
