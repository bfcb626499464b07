# Iteration 1 of the source study: residual network on (alpha, camber, log Re) without the physics-CL input, and an
# additive drag residual (CD is not constrained positive).
# Schema: aerorom.rom.train.ModelConfig.
name: iteration1
residual: true
inputs: [alpha_deg, camber, log_re]
lift_input: false
positive_drag: false
# network: per branch (lift, drag) `depth` hidden layers of `width` with `activation`, then `linear_layers`
# plain linear layers, then one output. Smooth activations extrapolate smoothly in log Re (test Re is outside).
width: 32
depth: 2
activation: tanh
linear_layers: 0
# Adam on the standardised residuals (MSE), cosine learning-rate decay.
lr: 0.003
lr_final: 3.0e-05
weight_decay: 0.0001
epochs: 3000
batch_size: 0
cl_loss_weight: 1.0
cd_loss_weight: 1.0
loss: mse
huber_delta: 0.05
lbfgs_steps: 0
lbfgs_tolerance: 0.0
dtype: float64
lbfgs_dtype: float64
eval_every: 10
# alpha range [deg] of the physics least-squares fit (the formulas model attached flow)
attached_alpha_min_deg: -5.0
attached_alpha_max_deg: 10.0
# Validation is the highest training Re (dataset.val_re), so selection trains on 3e5/5e5 only; the deployed model
# is then retrained from the same seed on train+val for the selected number of epochs, so it has all three training
# Re to extrapolate to the test Re from. Its val_* metrics are those of the held-out fit.
refit_with_val: true
# Selection: the validation curve is flat and noisy (+-10 % check to check) from a few hundred epochs on, so its
# single lowest check is noise: one ulp of difference in the training targets (what another CPU's kernels give)
# moved tuned's best epoch from 640 to 920 and its val objective by 3 %. "smoothed" keeps the first check whose
# 5-check trailing mean is within 2 % of the smoothed minimum: the same epoch under kernels=default, 1 and 4 ulps
# (benchmarks/rom_repro.py, metrics/seeds/<variant>_repro.json).
selection: smoothed
# The held-out run stops 1000 epochs after the smoothed validation minimum (patience): on the whole 3000 / 6000-epoch
# schedules every paper variant's minimum came within 400 epochs of the previous one, so the stop selects the same
# epoch (same weights) at a third of the epochs.
patience: 1000
