# The source study's dataset: 4 NACA sections x 4 Reynolds numbers, alpha -5..15 deg in 0.5 deg steps, Ncrit 9.
# Test = Re 1e6 (the study's split, ~160 points). Val = every polar at Re 8e5, the highest training Re: the test
# asks the model to extrapolate to a higher unseen Re, so validation (model selection, early stopping) does the same
# from 3e5/5e5. A random hold-out of whole (airfoil, Re) polars (val_fraction) measured interpolation between
# training Re and did not predict the test error. Models that refit on train+val still see all three training Re.
name: paper
airfoils: [NACA0012, NACA1212, NACA2412, NACA4412]
re: [300000.0, 500000.0, 800000.0, 1000000.0]
alpha_min: -5.0
alpha_max: 15.0
alpha_step: 0.5
ncrit: 9.0
xfoil_iter: 150
# A sweep branch ends after this many non-converged angles in a row (past stall XFOIL rarely recovers).
xfoil_stop_after: 3
timeout_s: 60.0
workers: 0
overwrite: false
max_failed_polars: 0
test_re: [1000000.0]
val_re: [800000.0]
val_fraction: 0.25  # ignored while val_re is set
outlier_window: 3
outlier_mad: 6.0
outlier_min_cl: 0.03
outlier_min_log_cd: 0.1
# Where the XFOIL processes run (never part of a polar's input, so switching engines re-runs nothing):
# local = a thread pool here (dataset.workers at once); dask = a Dask cluster: its scheduler at `address`
# (tcp://host:8786, started with `dask scheduler` + `dask worker`), or with address null a throwaway local cluster
# of `workers` processes on 127.0.0.1 (0 = dataset.workers, else all cores). Polars are byte-identical either way.
engine:
  kind: local
  address: null
  workers: 0
  timeout_s: 30.0
