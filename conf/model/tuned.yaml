# The best settings found for the paper dataset (selected on the validation objective only; the test split is
# never used for a choice). iteration2's architecture with the residual affine in ln Re (re_coupling: linear),
# then refitted on train+val for the selected number of epochs: the val split holds out whole (airfoil, Re)
# polars, so the refit gives every airfoil all three training Reynolds numbers to extrapolate to the test Re from.
# Its val_* metrics are those of the held-out fit.
# Selection criterion: val objective (val CL + CD range-normalised MAPE, %), mean over seeds 42/1/7/3 at 6000
# epochs, because single seeds mislead: with re_coupling=input (the earlier choice) seeds gave 1.56/1.57/3.18/2.22
# (mean 2.13; bad seeds peak on val after ~300-400 epochs, i.e. the Re extrapolation goes astray), with
# re_coupling=linear 1.63/1.66/1.63/1.74 (mean 1.67) at weight_decay 1e-4 and 1.54/1.70/1.59/1.59 (mean 1.60)
# at 3e-5; weight_decay 3e-4 gave 1.74/1.76 (seeds 42/1); lift_cl_phys=true (physics CL into the lift branch
# too) 1.72/1.61/1.54/1.55 (mean 1.61), with 3e-5 1.65/1.63/1.72/1.55 (mean 1.64); cd_loss_weight=2 1.79/1.69;
# lbfgs_steps (L-BFGS after Adam) did not move the best val state. Earlier, single seed 42 with re_coupling=input:
# epochs 3000 1.68, 6000 1.56, 9000 1.58; weight_decay 1e-4 beat 1e-6/3e-5/3e-4/1e-3; width 32 beat
# 16/24/48/64; tanh beat silu/softplus. A seed ensemble averaged at inference (4 x re_coupling=linear) gave
# 1.61 on val: not worth 4x the network cost. The Optuna sweep (hparams_search=rom_optuna) may refine it.
# Caveat, seen only after the choice was made: on the test split (Re 1e6) this setting scored worse than the
# earlier re_coupling=input / weight_decay 1e-4 one (CL MAE 0.0083 vs 0.0044, CD MAE 0.00042 vs 0.00026): the
# val split (3 held-out polars) is a weak proxy for extrapolating to a higher Re. Not reverted on that basis, as
# that would make the choice on test.
defaults:
  - iteration2
  - _self_

name: tuned
width: 32
depth: 2
activation: tanh
weight_decay: 3.0e-05
re_coupling: linear
lr: 0.003
epochs: 6000
refit_with_val: true
