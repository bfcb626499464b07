# The best settings found for the paper dataset (selected on the validation objective only; the test split is
# never used for a choice). Same architecture as iteration2, then refitted on train+val for the selected number
# of epochs: the val split holds out whole (airfoil, Re) polars, so the refit gives every airfoil all three
# training Reynolds numbers to extrapolate to the test Re from. Its val_* metrics are those of the held-out fit.
# Selection (val objective = val CL + CD range-normalised MAPE, %; seeds 42/1): epochs 3000 -> 1.68/1.69,
# 6000 -> 1.56/1.57, 9000 -> 1.58. At 3000-4000 epochs: weight_decay 1e-4 beat 1e-6 (1.87), 3e-5 (1.74),
# 3e-4 (1.78), 1e-3 (1.98); width 32 beat 16 (1.97), 24 (1.93), 48 (1.73), 64 (1.89); tanh beat silu (2.42),
# softplus (1.89); re_coupling=linear gave 1.79/1.70/1.72. The Optuna sweep (hparams_search=rom_optuna) may
# refine it.
defaults:
  - iteration2
  - _self_

name: tuned
width: 32
depth: 2
activation: tanh
weight_decay: 0.0001
lr: 0.003
epochs: 6000
refit_with_val: true
