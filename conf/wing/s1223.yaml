# @package _global_
# The rear wing is the Selig S1223 with its 25 % chord plain flap (issue 26): actuators alpha (the whole wing) and the
# flap deflection delta (flap_deg, + trailing edge down), each with its own position and rate limits. It switches what
# the lap reads for the wing and nothing else, so it goes with any car, controller and track:
# - the plant: the section dataset's XFOIL table (S1223 at flap -10..25 deg, Re 1.5e5-2e6, alpha -8..20);
# - the decider of aero=rom: models/s1223 (aero=xfoil_table decides with that table; aero=physics fits the
#   baseline's flap theory to it, with the hinge of conf/dataset/section.yaml);
# - the car's reference setting: vehicle.total_cda_m2 / total_cla_m2 are the whole car with the wing there, so at
#   the fixed setting the car has the same drag and downforce areas whichever wing it carries (f1: TUM's figures);
# - the controller's flap keys and the alpha range of this section (the camber keys are then unused).
# Setting: alpha 5 deg with the flap at 10 deg, section CL ~1.97 and CD ~0.036 at Re 6e5 (55 m/s): a high-downforce
# setting 5+ deg below the section's maximum lift (CLmax ~2.4 at alpha 10-12), inside the model's attached band
# (alpha -2..8) and on a training flap angle of models/s1223.
# Limits: alpha 2..12 deg: below 2 deg the section with its flap up separates on the lower surface (XFOIL's separated
# band, where it converges on few angles and jumps between flap angles: the plant would be filled, not XFOIL), above
# 12 deg it is at its maximum lift (past it, stalled). The flap over its data's whole range, -10..25 deg, at
# 100 deg/s (a small flap moves faster than the whole wing's 60 deg/s). DRS opens the flap to its low-drag stop,
# -10 deg (section CD 0.012 against 0.036, CL 1.21 against 1.97 at alpha 5 deg), alpha staying where it is.
# The study's S1223 laps, conf/experiment/s1223_{fixed,drs,predictive,oracle}.yaml on the five pipeline circuits, as
# one Hydra multirun (one MLflow parent run, a child run per lap), their table from the laps' metrics files:
#   aerorom-simulate --multirun experiment=s1223_fixed,s1223_drs,s1223_predictive,s1223_oracle
#     lap=Sakhir,Catalunya,Montreal,Budapest,Spielberg sim.compare_fixed=false
#     'publish.metrics_file=metrics/simulate/${experiment_name}/${track.name}.json'
#     'publish.trace_file=reports/traces/${experiment_name}/${track.name}.csv'
#     'publish.plots_dir=reports/figures/simulate/${experiment_name}/${track.name}'
#   aerorom-compare '+compare.laps={fixed:s1223_fixed,drs:s1223_drs,predictive:s1223_predictive,oracle:s1223_oracle}'
#     'compare.circuits=[Sakhir,Catalunya,Montreal,Budapest,Spielberg]' compare.out_dir=reports/lap_compare_s1223
#     compare.metrics_file=metrics/compare/s1223.json
aero:
  table_csv: ${paths.processed_dir}/section/all.csv
  model_dir: ${paths.models_dir}/s1223
  hinge_x: 0.75  # conf/dataset/section.yaml coordinate_section.hinge_x
vehicle:
  reference_alpha_deg: 5.0
  reference_flap_deg: 10.0
controller:
  alpha_deg: 5.0
  flap_deg: 10.0
  alpha_min_deg: 2.0
  alpha_max_deg: 12.0
  alpha_rate_deg_s: 60.0
  flap_min_deg: -10.0
  flap_max_deg: 25.0
  flap_rate_deg_s: 100.0
  drs_alpha_deg: 5.0
  drs_flap_deg: -10.0
  grid_flap: 5
  # A car with a front wing as well (vehicle=f1_2026): the same section, so its flap has the same limits and rate;
  # Corner Mode is its fixed setting, Straight Mode its low-drag stop. The predictive controller and the oracle keep
  # the aero balance within balance_band_pct of Corner Mode's (the predictive, deciding with the ROM, a margin inside)
  front_flap_deg: 10.0
  front_flap_min_deg: -10.0
  front_flap_max_deg: 25.0
  front_flap_rate_deg_s: 100.0
  grid_front_flap: 5
  balance_band_pct: 2.0
  balance_margin_pct: 0.05
