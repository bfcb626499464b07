# Lap simulation settings (schema: aerorom.simulation.SimConfig).
method: ode              # ode (SciPy solve_ivp, the reference) | qss (forward/backward, fast)
control_period_s: 0.04   # wing controller sample-and-hold period
ds_m: 5.0                # QSS node spacing
rtol: 1.0e-05            # ODE relative tolerance
start_speed_mps: 20.0    # open tracks (sprint); closed circuits are flying laps
trials: 1                # repeated laps with different wind seeds (only differ with wind.enabled)
compare_fixed: true      # also run the fixed-wing baseline (comparison plot, *_vs_fixed metrics)
wind:
  enabled: false
  speed_mps: 3.0
  gust_mps: 1.0
  seed: null             # null: the global seed (+ trial number)
