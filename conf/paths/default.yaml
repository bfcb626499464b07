# Where stages read and write. Relative paths are resolved against `root` (the project root by default).
root: ${oc.env:AEROROM_ROOT,.}
data_dir: ${.root}/data
raw_dir: ${.data_dir}/raw
processed_dir: ${.data_dir}/processed
models_dir: ${.root}/models
reports_dir: ${.root}/reports
metrics_dir: ${.root}/metrics
tracks_dir: ${.root}/../shared/tracks
