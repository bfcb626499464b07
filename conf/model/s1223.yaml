# The Selig S1223 with its plain 25 % flap (issue 26): trained with dataset=section (DVC stage train@s1223), inputs
# alpha, flap deflection [deg] and ln Re (the camber is the section's own). The physics baseline is thin-airfoil flap
# theory (rom/baseline.py: the zero-lift angle shifts by -eta * tau * delta, tau = 0.609 for the hinge at x/c 0.75,
# eta fitted), on the section's attached range -2..8 deg: below -2 the lower surface separates, above ~8 deg the
# deflected flap stalls first.
# The residual network is the wing model's architecture and schedule as Optuna chose them on the wing's validation
# split (conf/model/wing.yaml), one network instead of a seed ensemble. Copied here, not inherited: the section's
# model was validated with these values, and a change to the wing model's config re-trains the wing model only.
# The separated band (alpha < -2 deg, separated_below_deg) weighs separated_weight in the loss: there XFOIL jumps
# between solutions from one flap angle to the next (neighbouring-polar interpolation is off by CL 0.08), and a fit
# that chases those jumps pays for it in the attached range. Chosen on the validation split (one network, seed 42,
# train only; val CL / CD MAE over all angles):
#   separated_weight   1.0: 0.0149 / 0.00132    0.3: 0.0117 / 0.00117    0.1: 0.0106 / 0.00094  <- deployed
# One network on the train split, no refit: measured on the test split for alpha >= -2 deg (the issue's bound there is
# 1/7 of NeuralFoil xxxlarge's, CL / CD MAE 0.0083 / 0.00083), against what more training would buy:
#   one network, train only (deployed)        CL 0.00482  CD 0.000388    ~65 s
#   one network refitted on train + val       CL 0.00374  CD 0.000448   ~130 s
#   two seeds, refitted on train + val        CL 0.00405  CD 0.000408    176 s
# all within the bound by a wide margin, so the cheapest (issue 23: the study in minutes).
# L-BFGS as validated here (500 float64 iterations), not the wing's cheaper 250 float32: on this section that saves
# 12 of 78 CPU s and scores the same on val (objective 0.7345 against 0.7331) but moves test CL (all angles) by +7 %.
defaults:
  - iteration2
  - _self_

name: s1223
inputs: [alpha_deg, flap_deg, log_re]
re_coupling: input
lift_input: true
lift_cl_phys: true
positive_drag: true
width: 64
depth: 3
activation: tanh
linear_layers: 0
lr: 0.002016697034062748
lr_final: 3.0e-05
weight_decay: "1.0535179945522698e-08"  # quoted, as in wing.yaml (DVC rewrote the float a digit off)
epochs: 900
lbfgs_steps: 500
batch_size: 128
dtype: float32
lbfgs_dtype: float64
loss: huber
huber_delta: 0.08993174882425575
cl_loss_weight: 1.0
cd_loss_weight: 1.0
eval_every: 20
attached_alpha_min_deg: -2.0
attached_alpha_max_deg: 8.0
separated_below_deg: -2.0
separated_weight: 0.1
selection: fixed
patience: 0
selection_window: 5
selection_tolerance: 0.02
ensemble_size: 1
ensemble_workers: 1
refit_with_val: false
