# Two positions, as a drag-reduction system: open (low drag) where |kappa| < drs_kappa_open over the next
# drs_lookahead_m, otherwise closed at the fixed setting. Actuator rate limits apply.
kind: drs
alpha_deg: 15.0
camber: 0.02
drs_alpha_deg: 0.0
drs_camber: 0.0
drs_kappa_open: 0.003
drs_lookahead_m: 20.0
alpha_rate_deg_s: 60.0
camber_rate_per_s: 0.12
