# @package _global_
# Optuna search over the predictive (objective + preview) wing controller, through the simulate app:
#   aerorom-simulate -m hparams_search=controller_optuna [track=circuit track.name=Spielberg] [hydra.sweeper.n_trials=30]
# The objective is what aerorom-simulate returns: the lap time (s). Laps use the fast QSS solver. The objective's
# weights only matter as a ratio, so w_downforce stays 1 and w_drag is searched.
defaults:
  - override /hydra/sweeper: optuna
  - override /hydra/sweeper/sampler: tpe
  - override /controller: predictive

experiment_name: controller_optuna
sim:
  method: qss
  compare_fixed: false

hydra:
  sweeper:
    direction: minimize
    storage: ${oc.env:OPTUNA_STORAGE,'sqlite:///${paths.root}/optuna.db'}
    study_name: controller_${controller.kind}_${track.name}_${model.name}
    n_trials: 30
    n_jobs: 1
    sampler:
      # TPE that continues a resumed or shared study instead of replaying its start (aerorom.workflow.sweeps)
      _target_: aerorom.workflow.sweeps.ResumableTPESampler
      seed: ${seed}
      n_startup_trials: 8
    params:
      controller.w_drag: tag(log, interval(1.0, 200.0))
      controller.kappa_ref: tag(log, interval(0.002, 0.05))
      controller.preview_s: interval(0.0, 2.0)
