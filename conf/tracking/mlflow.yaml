# MLflow tracking into the SQLite store at the project root (open with: mlflow ui --backend-store-uri sqlite:///mlflow.db).
# Env MLFLOW_TRACKING_URI overrides `uri` (e.g. a shared server: http://mlflow.example:5000 or postgresql://...).
enabled: true
uri: sqlite:///${paths.root}/mlflow.db
# Artifacts (plots, configs, traces, models) of new experiments go here instead of the cwd's ./mlruns.
artifact_root: ${paths.root}/mlartifacts
# One naming scheme (descriptions are set in the UI when an experiment is created):
#   aerorom         every stage run, named "<stage> · <what>" ("simulate · iteration3 · Montreal"); filter by tags
#   aerorom-sweeps  Hydra multiruns / Optuna sweeps: a parent run per sweep, its jobs nested under it
#   study           the comparison: one run per iteration with ROM accuracy + lap results (aerorom-report)
experiment_name: aerorom
sweep_experiment_name: aerorom-sweeps
study_experiment_name: study
# Model-registry name of the PI-ROM, one per dataset (validation scores are comparable only on the same data):
# aerorom-pirom-wing (the wing model the lap deploys), aerorom-pirom-paper (the source study's protocol). The alias
# `champion` follows the best validation score among a name's versions. Only single training runs register
# (register: auto); a sweep's trials never do.
registered_model: aerorom-pirom-${dataset.name}
register: auto
