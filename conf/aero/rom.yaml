# The controller decides with the PI-ROM (or seed ensemble) in ${paths.models_dir}/wing, trained on the wing dataset
# (NACA m412, camber 0-6 %, Re 1.5e5-2e6, alpha -8..20 deg); the plant always uses that dataset's XFOIL table.
# experiment=iteration1/2/3 point model_dir back at their paper models (${paths.models_dir}/${model.name}).
kind: rom
table_csv: ${paths.processed_dir}/wing/all.csv
model_dir: ${paths.models_dir}/wing
