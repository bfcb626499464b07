# Source study iteration 1: alpha and camber scheduled linearly from |kappa| (full corner setting from kappa_ref).
kind: curvature
kappa_ref: 0.01
alpha_min_deg: -5.0
alpha_max_deg: 15.0
camber_min: 0.0
camber_max: 0.04
alpha_rate_deg_s: 60.0
camber_rate_per_s: 0.12
