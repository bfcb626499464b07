# Source study iteration 1 on a lift target: camber and the target section CL scheduled linearly from |kappa| (full
# corner setting from kappa_ref); the angle of attack inverts the aero model (the ROM) for that CL at the camber and Re.
kind: curvature
kappa_ref: 0.01
alpha_min_deg: -5.0
alpha_max_deg: 15.0
camber_min: 0.0
camber_max: 0.04
alpha_rate_deg_s: 60.0
camber_rate_per_s: 0.12
cl_target_low: 0.0
cl_target_high: 1.35
invert_grid: 25
