# Source study iteration 3: each step maximise J = w_downforce*corner*CL - w_drag*(1-corner)*CD over the reachable
# (rate-limited) box of alpha x camber, queried vectorised from the aero model (corner = min(|kappa|/kappa_ref, 1)).
# hparams_search=controller_optuna tunes w_drag, kappa_ref (and preview_s for predictive).
kind: objective
w_downforce: 1.0
w_drag: 20.0
kappa_ref: 0.01
grid_alpha: 9
grid_camber: 5
alpha_min_deg: -5.0
alpha_max_deg: 15.0
camber_min: 0.0
camber_max: 0.04
alpha_rate_deg_s: 60.0
camber_rate_per_s: 0.12
