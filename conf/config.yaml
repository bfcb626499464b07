# Primary config shared by every aerorom-* app (one tree, so `experiment=...` can set any group for any stage).
defaults:
  - paths: default
  - dataset: paper
  - model: iteration2
  - track: sprint
  - vehicle: default
  - controller: objective
  - aero: rom
  - sim: default
  - tracking: mlflow
  - _self_
  - experiment: null
  - hparams_search: null

# Global seed: data splits, network initialisation, batching, wind disturbances.
seed: 42
# Name of the experiment (an `experiment=` config sets it); used for MLflow experiment names and output folders.
experiment_name: default

hydra:
  job:
    chdir: false
  run:
    dir: outputs/${hydra:job.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/${hydra:job.name}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra:job.num}
