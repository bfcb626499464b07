# The controller decides with the PI-ROM in ${paths.models_dir}/${model.name} (the plant always uses the XFOIL table).
kind: rom
table_csv: ${paths.processed_dir}/paper/all.csv
model_dir: ${paths.models_dir}/${model.name}
