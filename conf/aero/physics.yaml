# The controller decides with the physics-only baseline (thin-airfoil lift + drag polar) fitted to the XFOIL table.
kind: physics
table_csv: ${paths.processed_dir}/wing/all.csv
model_dir: null
