# @package _global_
# Optuna search over the PI-ROM residual network, through the train app:
#   aerorom-train -m hparams_search=rom_optuna [model=iteration2] [hydra.sweeper.n_trials=20]
# The wing ensemble's sweep (one member per trial, no refit: <= 60 s of CPU a trial; the search space is given on the
# command line, replacing `params` below key by key; run as two workers sharing the study, each with its own seed and
# sweep folder; report: reports/rom_sweep/README.md):
#   aerorom-train -m hparams_search=rom_optuna dataset=wing model=wing tracking=none seed=<worker> \
#     hydra.sweeper.n_trials=15 hydra.sweeper.sampler.n_startup_trials=8 \
#     hydra.sweeper.storage=sqlite:///outputs/optuna/rom_wing.db hydra.sweeper.study_name=rom_wing_fast \
#     hydra.sweep.dir=outputs/optuna/multirun_fast_w<worker> \
#     model.ensemble_size=1 model.refit_with_val=false model.dtype=float32 model.lbfgs_dtype=float32 \
#     model.lbfgs_tolerance=1e-5 model.depth=3 model.activation=tanh model.loss=huber \
#     'model.width=choice(48,64)' 'model.lr=tag(log,interval(2e-3,1e-2))' \
#     'model.weight_decay=tag(log,interval(1e-8,1e-5))' 'model.epochs=choice(100,200)' \
#     'model.batch_size=choice(256,512)' 'model.lbfgs_steps=choice(250,500)' \
#     'model.huber_delta=tag(log,interval(0.02,0.2))'
# The objective is what aerorom-train returns: the validation objective (val CL + CD range-normalised MAPE, %);
# the test split is never looked at. Trials persist in the Optuna storage, so a stopped sweep resumes where it was
# and several workers (processes or machines) can share one study (see README: scaling out).
defaults:
  - override /hydra/sweeper: optuna
  - override /hydra/sweeper/sampler: tpe

experiment_name: rom_optuna
# Each trial keeps its model and metrics in its own job folder, never overwriting the pipeline's models/ and metrics/.
paths:
  models_dir: ${hydra:runtime.output_dir}/models
  metrics_dir: ${hydra:runtime.output_dir}/metrics
  reports_dir: ${hydra:runtime.output_dir}/reports

hydra:
  sweeper:
    direction: minimize
    # Env OPTUNA_STORAGE (e.g. postgresql://user:pass@host/optuna) lets workers on many machines share the study.
    storage: ${oc.env:OPTUNA_STORAGE,'sqlite:///${paths.root}/optuna.db'}
    study_name: rom_${model.name}
    n_trials: 20
    # trials asked per batch; with the basic launcher they run one after another, with hydra/launcher=joblib in parallel
    n_jobs: 1
    sampler:
      # TPE that continues a resumed or shared study instead of replaying its start (aerorom.workflow.sweeps)
      _target_: aerorom.workflow.sweeps.ResumableTPESampler
      seed: ${seed}
      n_startup_trials: 8
    # A trial costs ~epochs x steps per epoch (full batch = 1 step; 128 = 3 on the paper data) plus ~10 s of app
    # start-up; on the paper data with patience (conf/model/iteration1.yaml) 10 s to ~1 min here.
    params:
      model.width: choice(16, 32, 64, 96)
      model.depth: range(1, 4)
      model.activation: choice(tanh, silu, softplus, sigmoid)
      model.lr: tag(log, interval(3e-4, 1e-2))
      model.weight_decay: tag(log, interval(1e-8, 1e-3))
      model.epochs: choice(500, 1000, 2000, 3000)
      model.batch_size: choice(0, 128, 256)
