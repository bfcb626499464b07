# A GT-like car with an explicit, fairly large active rear wing (schema: aerorom.simulation.vehicle.VehicleConfig).
name: default
mass_kg: 1200.0
air_density: 1.2
power_w: 400000.0
drivetrain_efficiency: 0.9
rolling_resistance: 0.015
body_cda_m2: 0.75
body_cla_m2: 1.5
total_cda_m2: null
total_cla_m2: null
mu_x: 1.5
mu_y: 1.6
tyre_reference_load_n: 3000.0
mu_load_sensitivity: 5.0e-05
n_tyres: 4
has_wing: true
wing:
  area_m2: 0.6
  span_m: 1.5
  chord_m: 0.2   # element chord: sets the Reynolds number (3e5 at 22 m/s, 8e5 at 60 m/s)
  span_efficiency: 1.2   # endplates
