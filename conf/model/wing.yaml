# The active rear wing's section model: NACA m412, camber 0-6 %, Re 1.5e5-2e6, alpha -8..20 deg (into stall); trained
# with dataset=wing. Test/val hold out whole cambers or Reynolds numbers with training neighbours on both sides, so
# this is interpolation: ln Re is a hidden-layer input (re_coupling: input), not the affine extrapolation of `tuned`.
# The physics baseline fits the attached range only; the residual carries stall (depth 3, width 64, the physics CL
# in both branches).
# Deployed as a seed ensemble (ensemble_size 5: seeds seed..seed+4, mean CL/CD; rom/ensemble.py), each member
# refitted on train+val for the same fixed schedule (refit_with_val; its val_* metrics are the held-out fit's).
# Selection: a deterministic fixed-length schedule (selection: fixed; Adam + cosine over `epochs`, the last state is
# kept), the length chosen by the sweep on val: no best-epoch jump between CPUs (see ModelConfig.selection).
#
# Hyper-parameters: Optuna TPE (seed 42) on the VALIDATION objective only (val CL + CD range-normalised MAPE, %;
# one member, no refit), Hydra multirun `hparams_search=rom_optuna dataset=wing model=wing`, SQLite storage
# outputs/optuna/rom_wing.db (command in conf/hparams_search/rom_optuna.yaml), activation tanh, single-threaded.
#   stage 1 (study rom_wing, 10 trials, 5 random startup, 25-86 s each): width {32,48,64}, depth {2,3},
#     lr log[1e-3,1e-2], weight_decay log[1e-9,1e-5], epochs {300,600,900}, batch_size {128,256},
#     cd_loss_weight {1,2,4}, lift_cl_phys {true,false}
#       trial  width depth  lr       wd       epochs batch cd_w cl_phys  val obj  val CL MAE
#        9     64    3      4.28e-3  4.7e-7   600    128   1    true     0.433    0.0055   <- selected
#        8     64    3      4.64e-3  9.6e-6   600    128   1    true     0.459
#        5     64    2      9.32e-3  5.4e-6   600    128   1    true     0.472    0.0066
#        6     64    2      9.75e-3  6.1e-6   600    128   1    true     0.476    0.0068
#        4     48    2      6.54e-3  6.7e-7   600    128   1    false    0.507    0.0069
#        2,7,3,1,0 (batch 256, or 300 epochs, or lr < 3e-3)                    0.57-1.17
#   stage 2 (study rom_wing_stage2, longer/wider: width {64,96}, depth {2,3}, lr log[4e-3,2.5e-2], wd log[1e-7,1e-4],
#     epochs {600,1200}, batch {64,128}; cd_loss_weight 1, lift_cl_phys true): 1 trial completed (width 96, depth 2,
#     lr 5.3e-3, 1200 epochs, batch 128: 0.463, 143 s), the second (batch 64, ~4.5 min per fit) stopped for time.
# Reproducibility (benchmarks/rom_repro.py -> metrics/seeds/wing_repro.json): seed 42 retrained in another process
# gives bit-identical metrics (val objective 0.433022 in the sweep and in the ensemble's first member); with every
# training target moved by 4 ulps (stand-in for another CPU's rounding) test CL MAE moves 2.6e-6 relative, CD MAE
# 9e-10, CL max |error| 8e-5; the fixed schedule keeps epoch 600 (best-on-val would keep 560 in both runs here).
# Committed test metrics reproduce within 1e-4 relative on MAE/R2 and 1e-3 on max |error| (seed spread, the
# upper bound if a CPU's rounding sends training elsewhere: CL MAE std/mean 8 %, CD 5 %; metrics/seeds/wing.json).
#   Longer schedules did not beat trial 9 on val; the CL error is dominated by post-stall points (val max |dCL| 0.36).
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
lr: 0.004275581165081587
lr_final: 3.0e-05
weight_decay: 4.7198813596476803e-07
epochs: 600
batch_size: 128
cl_loss_weight: 1.0
cd_loss_weight: 1.0
eval_every: 20
attached_alpha_min_deg: -5.0
attached_alpha_max_deg: 10.0
selection: fixed
refit_with_val: true
selection_window: 5
selection_tolerance: 0.02
ensemble_size: 5
