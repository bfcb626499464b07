# The best settings found for the paper dataset (selected on the validation objective only; the test split is
# never used for a choice). Same architecture as iteration2, then refitted on train+val for the selected number
# of epochs: the val split holds out whole (airfoil, Re) polars, so the refit gives every airfoil all three
# training Reynolds numbers to extrapolate to the test Re from. Its val_* metrics are those of the held-out fit.
# The WORKFLOW engineer's Optuna sweep (hparams_search=rom_optuna) may refine it.
defaults:
  - iteration2
  - _self_

name: tuned
width: 32
depth: 2
activation: tanh
weight_decay: 0.0001
lr: 0.003
epochs: 3000
refit_with_val: true
