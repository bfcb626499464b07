# A GT-like car with an explicit, fairly large active rear wing (schema: aerorom.simulation.vehicle.VehicleConfig).
# The same two-axle model as the F1 car, kept simple for closed-form checks: no load transfer (cog_height_m 0),
# all-wheel drive, flat power, 50/50 weight. Aero balance: the front (splitter, floor) carries 1.1 of the body's
# 1.5 m^2 lift area, so the car is rear-limited (oversteer at the limit) with the wing anywhere in its range and
# close to neutral at the largest setting (15 deg, camber 0.04: rear ClA 0.4 + 0.63 vs front 1.1). The rear wing is
# the balance tool, as on a GT car: more wing -> more rear grip -> faster corners, up to neutral; a car that is
# front-limited already (the F1 car with TUM's data) gains nothing in steady corners from its rear wing.
name: default
mass_kg: 1200.0
air_density: 1.2
power_w: 400000.0
drivetrain_efficiency: 0.9
rolling_resistance: 0.015
body_cda_m2: 0.75
body_cla_m2: 1.5
front_cla_m2: 1.1
total_cda_m2: null
total_cla_m2: null
mu_x: 1.5
mu_y: 1.6
tyre_reference_load_n: 3000.0
mu_load_sensitivity: 5.0e-05
has_wing: true
wing:
  area_m2: 0.6
  span_m: 1.5
  chord_m: 0.2   # element chord: sets the Reynolds number (3e5 at 22 m/s, 8e5 at 60 m/s)
  span_efficiency: 1.2   # endplates
