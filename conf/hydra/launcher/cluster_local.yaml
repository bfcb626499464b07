# @package hydra.launcher
# The cluster launcher (hydra-submitit-launcher) on this machine: each multirun job runs as its own submitit
# process, as it would on a SLURM node (see cluster.yaml), so a sweep can be tried before it is queued:
#   aerorom-train -m hparams_search=rom_optuna hydra/launcher=cluster_local hydra.sweeper.n_jobs=2
defaults:
  - submitit_local

timeout_min: 60
cpus_per_task: 1
tasks_per_node: 1
nodes: 1
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
