# A real racing section with a plain flap (issue 26): the Selig S1223, the classic high-lift section, from the UIUC
# coordinate file aerosandbox ships, its 25 % chord flap deflected by XFOIL's own GDES FLAP (hinge at x/c 0.75 on the
# camber line) and re-panelled. Every polar is one (flap angle, Re) pair; the camber/thickness columns are the
# section's own (from its coordinates, the same for every flap angle).
# Flap angles -10..25 deg (+ trailing edge down): a training grid 5 deg apart (-10, -5, 0, 5, 10, 15, 20, 25) plus
# four held-out angles midway between training neighbours (-2.5, 2.5, 12.5, 17.5), so a held-out polar is always an
# interpolation between two training polars 5 deg of flap apart (the spacing the issue's interpolation floor is
# measured at). 12 flap angles.
# Re: the wing's 12 values, log-spaced 1.5e5..2e6 (ratio 1.266), rounded to 3 significant digits (XFOIL prints Re
# with 3 digits below 1e6), so the section shares the wing dataset's Reynolds grid and held-out Re.
# alpha -8..20 deg in 0.5 deg steps, into stall (non-converged points stay missing).
# 144 polars x 57 angles = 8208 points; XFOIL spends ~0.13 s a point on the S1223 (spec.COORDINATE_SECONDS_PER_POINT;
# 0.042 for a NACA section), ~1070 CPU-s, ~9 min wall on 2 workers. Measured: 0.133 s a point, 13.3 min wall on 2
# workers under load (4 minutes of it 4 polars that hang and are killed at timeout_s, see max_failed_polars).
# Splits by whole polars, held out by flap angle OR Re (interpolation only: every held-out flap angle / Re has
# training neighbours on both sides, one grid step away):
#   test  = flap in test_flap OR re in test_re                       (44 polars; 43 and 2137 points generated)
#   val   = not test AND (flap in val_flap OR re in val_re)          (36 polars; 34 and 1668 points)
#   train = everything else (64 polars; 63 and 3142 points: never a test or val flap angle, nor a test or val Re)
# Below alpha -2 deg (separated_below_deg) the S1223's lower surface separates and XFOIL's solution jumps from one
# flap angle to the next; the jump lies across polars, which the per-polar outlier filter never compares, so the
# cleaning treats the band like any other point and counts it apart: band_* columns of cleaning_report.csv and
# points_band_* in metrics/prepare/section.json (of 1728 band angles: 449 not converged, 324 flagged as outliers
# along alpha, 955 kept). Where each polar re-attaches (its largest cl rise) varies: median -1.25 deg at flap -10,
# -3.5 at flap 10..25, single polars anywhere from -7.5 to +1.5 deg: -2 is the issue's typical bound, not a sharp one.
name: section
airfoils: []
coordinate_section:
  airfoil: s1223
  hinge_x: 0.75
  flap_deg: [-10.0, -5.0, -2.5, 0.0, 2.5, 5.0, 10.0, 12.5, 15.0, 17.5, 20.0, 25.0]
  separated_below_deg: -2.0
re: [150000.0, 190000.0, 240000.0, 304000.0, 385000.0, 487000.0, 616000.0, 780000.0, 987000.0, 1250000.0,
     1580000.0, 2000000.0]
alpha_min: -8.0
alpha_max: 20.0
alpha_step: 0.5
ncrit: 9.0
xfoil_iter: 150
xfoil_stop_after: 3
timeout_s: 120.0      # the S1223 into stall: ~8 s a polar alone, several times that under contention
workers: 2            # the machine is shared: never more than 2 XFOIL processes
overwrite: false
# 4 polars hang in XFOIL (killed at 120 s every time: XFOIL is deterministic, a longer limit only waits longer):
# flap 2.5 at Re 7.8e5, flap 10 at 3.04e5 and 3.85e5, flap 20 at 4.87e5; missing, reported in cleaning_report.csv.
# The one followed (flap 10, Re 3.04e5, 400 s): on the way down, at alpha -5 deg in the separated band, the viscous
# solution diverges (CD = Infinity, rms 4.6e3) and XFOIL never returns to its prompt.
# Two spare: a change of XFOIL input that hangs one more polar is reported, not fatal.
max_failed_polars: 6
test_flap: [-2.5, 12.5]
test_re: [304000.0, 987000.0]
val_flap: [2.5, 17.5]
val_re: [487000.0, 1580000.0]
val_fraction: 0.25    # ignored: val_re / val_flap are set
outlier_window: 3
outlier_mad: 6.0
outlier_min_cl: 0.03
outlier_min_log_cd: 0.1
outlier_max_flags: 3  # per polar and quantity, as the wing (a stalled polar is not one long jump)
# where XFOIL runs: local threads or a Dask cluster (see conf/dataset/paper.yaml)
engine:
  kind: local
  address: null
  workers: 0
  timeout_s: 30.0
