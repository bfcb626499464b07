# A wider NACA 4-digit design space for later work: camber 0-6 %, camber position 0.2-0.6, thickness 9-18 %,
# Re 2e5-3e6. 24 Latin-hypercube sections (snapped to the digit grid: 23 distinct) plus the paper's four,
# x 5 Re x 41 angles = 135 polars, 5535 points. aerorom-data prints the estimate first (~3 CPU-min); measured
# here: 4 CPU-min / 5.2 min wall on 1 worker, of which 2 min are two polars XFOIL cannot solve (NACA6210 and
# NACA4209 at Re 2e5: every point fails, the 60 s timeout kills them). Those are tolerated and reported missing.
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
max_failed_polars: 10
