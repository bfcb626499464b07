# F1-like car for real circuits: TUM laptime-simulation's F1_Shanghai.ini (schema:
# aerorom.simulation.vehicle.VehicleConfig). CdA 1.56 m^2 and the rear ClA 2.68 m^2 are the whole car with its wing
# at the fixed setting (reference_alpha_deg/camber at reference_speed_mps): the body gets the rest.
name: f1
mass_kg: 733.0
air_density: 1.18
gravity: 9.81
# Power unit: TUM's engine curve through its gearbox (each gear's rotating-mass factor divides the wheel force, as
# TUM does), plus the 120 kW e-motor from 27.8 m/s. Energy store: TUM's rule (4 MJ at the line, harvesting while
# driving and braking) never empties it on the reference circuits (lowest store 1.8 MJ in the prototype), so the
# e-motor is simply always available above its speed; a flat 695 kW power would make laps ~1.5 % too fast.
power_w: 575000.0
engine_power_drop_w: 41000.0
engine_rpm_begin: 10500.0
engine_rpm_max: 11400.0
engine_rpm_end: 12200.0
gear_ratios: [0.04, 0.070, 0.095, 0.117, 0.143, 0.172, 0.190, 0.206]
gear_shift_rpm: [10000.0, 11800.0, 11800.0, 11800.0, 11800.0, 11800.0, 11800.0, 13000.0]
gear_inertia_factors: [1.16, 1.11, 1.09, 1.08, 1.08, 1.08, 1.07, 1.07]
tyre_circumference_m: 2.073
drivetrain_efficiency: 0.96
emotor_power_w: 120000.0
emotor_min_speed_mps: 27.8
emotor_efficiency: 0.9
rolling_resistance: 0.03
body_cda_m2: null
body_cla_m2: null
total_cda_m2: 1.56
total_cla_m2: 4.88      # c_z_a_f 2.20 + c_z_a_r 2.68
front_cla_m2: 2.20
reference_speed_mps: 55.0
reference_alpha_deg: 15.0
reference_camber: 0.02
cog_to_front_axle_m: 1.968
cog_to_rear_axle_m: 1.632
cog_height_m: 0.335
track_front_m: 1.6
track_rear_m: 1.6
driven_axle: rear
front_brake_weak_side: true
mu_x: 1.65
mu_y: 1.85
mu_x_rear: 1.95
mu_y_rear: 2.15
tyre_reference_load_n: 3000.0
mu_load_sensitivity: 5.0e-05
has_wing: true
wing:
  area_m2: 0.8            # main plane + flap planform
  span_m: 1.0
  chord_m: 0.18           # element chord: Re 3e5 at 25 m/s, 1e6 at 83 m/s
  span_efficiency: 1.9    # endplates raise the effective aspect ratio
