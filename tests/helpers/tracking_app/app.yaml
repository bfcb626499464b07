# Primary config of tests/helpers/tracking_app/app.py: the project's own paths + tracking groups (found through
# hydra.searchpath=[file://<repo>/conf], passed by the tests) and the project's multirun callback.
defaults:
  - paths: default
  - tracking: mlflow
  - _self_
  - hparams_search: null

seed: 0
experiment_name: toy
# the toy app keeps its runs and its sweeps in an experiment of its own
tracking:
  experiment_name: toy
  sweep_experiment_name: toy
  registered_model: aerorom-pirom
iteration: "0"
toy:
  x: 0.0
  y: 0.0
  sleep_s: 0.0  # lets the stop/resume test interrupt a sweep mid-way
  fail_at_x: null  # the job with this x raises (a failing multirun job)
# The ROM group's searchable keys, so hparams_search=rom_optuna sweeps this app exactly as it sweeps aerorom-train.
model:
  name: toy
  width: 32
  depth: 2
  activation: tanh
  lr: 0.003
  weight_decay: 1.0e-6
  epochs: 100
  batch_size: 0

hydra:
  job:
    chdir: false
  sweep:
    subdir: ${aerorom_job_folder:${hydra:sweep.dir},${hydra:job.num}}  # as conf/config.yaml: never one folder twice
  callbacks:
    mlflow_parent:
      _target_: aerorom.workflow.tracking.multirun.MultirunParentCallback
