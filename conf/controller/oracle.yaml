# The oracle (QSS only: sim.method=qss): at every node the wing setting within the actuator's position limits that
# maximises the cornering limit, the acceleration or the deceleration, whichever the phase needs (rate limits
# ignored); candidates: 5 x 3 (alpha x camber) over the limits plus the fixed and DRS settings. The yardstick for
# the other controllers (aerorom-compare: each one's gain over fixed as a share of the oracle's).
kind: oracle
alpha_deg: 15.0
camber: 0.02
drs_alpha_deg: 0.0
drs_camber: 0.0
alpha_min_deg: -5.0
alpha_max_deg: 15.0
camber_min: 0.0
camber_max: 0.04
