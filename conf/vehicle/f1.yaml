# F1-like car for real circuits. CdA 1.56 m^2 and ClA 4.88 m^2 are the whole car with its wing at the fixed setting
# (reference_alpha_deg/camber at reference_speed_mps); the body gets the rest.
name: f1
mass_kg: 733.0
air_density: 1.18
power_w: 695000.0
drivetrain_efficiency: 0.96
rolling_resistance: 0.03
body_cda_m2: null
body_cla_m2: null
total_cda_m2: 1.56
total_cla_m2: 4.88
reference_speed_mps: 55.0
reference_alpha_deg: 15.0
reference_camber: 0.02
mu_x: 1.8     # 1.65-1.95 at 3000 N per tyre
mu_y: 2.0     # 1.85-2.15 at 3000 N per tyre
tyre_reference_load_n: 3000.0
mu_load_sensitivity: 5.0e-05
n_tyres: 4
has_wing: true
wing:
  area_m2: 0.8            # main plane + flap planform
  span_m: 1.0
  chord_m: 0.18           # element chord: Re 3e5 at 25 m/s, 1e6 at 83 m/s
  span_efficiency: 1.9    # endplates raise the effective aspect ratio
