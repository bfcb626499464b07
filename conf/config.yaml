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
# Which iteration of the source study an experiment reproduces (an `experiment=` config sets it; an MLflow tag).
iteration: none

hydra:
  job:
    chdir: false
  run:
    dir: outputs/${hydra:job.name}/${now:%Y-%m-%d_%H-%M-%S-%f}
  sweep:
    dir: multirun/${hydra:job.name}/${now:%Y-%m-%d_%H-%M-%S-%f}
    subdir: ${hydra:job.num}
  callbacks:
    # A multirun is one MLflow parent run; every job's tracked_run becomes its child (see aerorom.tracking).
    mlflow_parent:
      _target_: aerorom.tracking.MultirunParentCallback

# aerorom-evaluate (schema aerorom.evaluation.EvaluateConfig): speed-benchmark sizes (tests make them small) and
# the optional NeuralFoil comparison on the same test split.
evaluate:
  n_single: 20000
  n_batch: 100000
  repeats: 5
  xfoil_repeats: 3
  neuralfoil: true
