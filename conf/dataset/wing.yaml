# The active rear wing's section family: NACA m412 with camber m = 0..6 % in 0.5 % steps (13 sections). XFOIL's NACA
# command takes only whole-percent digits, so fractional cambers (NACA1.5412 ...) are written by aerorom with
# XFOIL's own NACA 4-digit construction and LOADed + PANEd (identical polars to the built-in command for 2412/4412).
# 12 Re log-spaced 1.5e5..2e6 (ratio 1.266), rounded to 3 significant digits (XFOIL prints Re with 3 digits below
# 1e6); alpha -8..20 deg in 0.5 deg steps, into stall (non-converged points stay missing).
# 156 polars x 57 angles = 8892 points; ~2.4 CPU-s per polar, a few minutes wall on 2 workers.
# Splits by whole polars, held out by camber OR Re (interpolation only: every held-out camber / Re has training
# neighbours on both sides, one grid step away):
#   test  = camber in test_camber OR re in test_re                   (46 polars)
#   val   = not test AND (camber in val_camber OR re in val_re)      (38 polars)
#   train = everything else (72 polars: never a test or val camber, nor a test or val Re)
name: wing
airfoils: []
section:
  camber: [0.0, 0.005, 0.01, 0.015, 0.02, 0.025, 0.03, 0.035, 0.04, 0.045, 0.05, 0.055, 0.06]
  camber_pos: 0.4
  thickness: 0.12
re: [150000.0, 190000.0, 240000.0, 304000.0, 385000.0, 487000.0, 616000.0, 780000.0, 987000.0, 1250000.0,
     1580000.0, 2000000.0]
alpha_min: -8.0
alpha_max: 20.0
alpha_step: 0.5
ncrit: 9.0
xfoil_iter: 150
xfoil_stop_after: 3
timeout_s: 60.0       # slowest polar in the trial: 11.5 s wall under contention
workers: 2            # the machine is shared: never more than 2 XFOIL processes
overwrite: false
max_failed_polars: 3
test_camber: [0.015, 0.035]
test_re: [304000.0, 987000.0]
val_camber: [0.005, 0.025]
val_re: [487000.0, 1580000.0]
val_fraction: 0.25    # ignored: val_re / val_camber are set
outlier_window: 3
outlier_mad: 6.0
outlier_min_cl: 0.03
outlier_min_log_cd: 0.1
outlier_max_flags: 3  # per polar and quantity: polars into stall at low Re otherwise cascade (53 of 57 flagged)
# where XFOIL runs: local threads or a Dask cluster (see conf/dataset/paper.yaml)
engine:
  kind: local
  address: null
  workers: 0
  timeout_s: 30.0
