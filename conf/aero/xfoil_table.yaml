# The controller decides with the XFOIL table itself (the reference: what having XFOIL in the loop would give).
kind: xfoil_table
table_csv: ${paths.processed_dir}/wing/all.csv
model_dir: null
