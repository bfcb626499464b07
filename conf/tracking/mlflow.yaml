# MLflow tracking into the SQLite store at the project root (open with: mlflow ui --backend-store-uri sqlite:///mlflow.db).
# Env MLFLOW_TRACKING_URI overrides `uri` (e.g. a shared server: http://mlflow.example:5000 or postgresql://...).
enabled: true
uri: sqlite:///${paths.root}/mlflow.db
# Artifacts (plots, configs, traces, models) of new experiments go here instead of the cwd's ./mlruns.
artifact_root: ${paths.root}/mlartifacts
experiment_name: ${experiment_name}
# Model-registry name of the PI-ROM; the best variant carries the alias `champion`.
registered_model: aerorom-pirom
