# The active rear wing's section model: NACA m412, camber 0-6 %, Re 1.5e5-2e6, alpha -8..20 deg (into stall); trained
# with dataset=wing. Test/val hold out whole cambers or Reynolds numbers with training neighbours on both sides, so
# this is interpolation: ln Re is a hidden-layer input (re_coupling: input), not the affine extrapolation of `tuned`.
# The physics baseline fits the attached range only; the residual carries stall, so it gets depth, width and the
# physics CL in both branches (lift_cl_phys).
# Selection: a deterministic fixed-length schedule (selection: fixed), its length chosen by the sweep on val, so the
# kept state never jumps between epochs on another CPU (see ModelConfig.selection).
# Schema: aerorom.rom.train.ModelConfig.
defaults:
  - iteration2
  - _self_

name: wing
inputs: [alpha_deg, camber, log_re]
re_coupling: input
lift_input: true
lift_cl_phys: true
positive_drag: true
width: 64
depth: 3
activation: tanh
linear_layers: 0
lr: 0.003
lr_final: 3.0e-05
weight_decay: 1.0e-08
epochs: 800
batch_size: 128
cl_loss_weight: 1.0
cd_loss_weight: 1.0
eval_every: 20
attached_alpha_min_deg: -5.0
attached_alpha_max_deg: 10.0
selection: fixed
refit_with_val: false
selection_window: 5
selection_tolerance: 0.02
ensemble_size: 5
