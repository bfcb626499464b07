# @package hydra.launcher
# A SLURM cluster through hydra-submitit-launcher: every multirun job (a sweep's trials, a grid of stages) is one
# SLURM job, sbatch'ed from the machine that runs the multirun:
#   aerorom-train -m hparams_search=rom_optuna hydra/launcher=cluster hydra.launcher.partition=cpu
# The jobs share the Optuna study and the MLflow server only if both are reachable from the nodes: set
# OPTUNA_STORAGE=postgresql://... and MLFLOW_TRACKING_URI=http://mlflow-host:5000 (SQLite files do not scale out).
# Try the same launcher on one machine first with hydra/launcher=cluster_local.
defaults:
  - submitit_slurm

timeout_min: 240
cpus_per_task: 2
mem_gb: 8
tasks_per_node: 1
nodes: 1
partition: null
# how many jobs of one multirun run at once (an Optuna batch is hydra.sweeper.n_jobs trials)
array_parallelism: 16
# the job folder (logs, pickled jobs) stays inside the multirun's sweep dir
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
