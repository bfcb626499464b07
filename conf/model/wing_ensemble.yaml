# The active rear wing's section model as a seed ensemble: NACA m412, camber 0-6 %, Re 1.5e5-2e6, alpha -8..20 deg
# (into stall); trained with dataset=wing. The lap deploys `wing`, one network distilled from this ensemble.
# Test/val hold out whole cambers or Reynolds numbers with training neighbours on both sides, so this is
# interpolation: ln Re is a hidden-layer input (re_coupling: input), not the affine extrapolation of `tuned`.
# The physics baseline fits the attached range only; the residual carries stall (depth 3, width 64, the physics CL
# in both branches).
# Seed ensemble (ensemble_size 5: seeds seed..seed+4, mean CL/CD; rom/ensemble.py), each member refitted on
# train+val for the same fixed schedule (refit_with_val; its val_* metrics are the held-out fit's). The members train
# side by side as one stacked network (rom.network.StackedNetworks: each its own initial weights and mini-batch
# order, so each ends where it would alone), in one process per core (ensemble_workers 0), each on one thread.
# Selection: a deterministic fixed-length schedule (selection: fixed): Adam + cosine over `epochs` (float32, batch
# 256), then up to `lbfgs_steps` full-batch L-BFGS iterations (float32; ended early once the objective falls by
# less than lbfgs_tolerance over eval_every iterations); the last state is kept (no best-epoch jump between CPUs).
# Loss: huber (quadratic below huber_delta standardised units, linear above): XFOIL's post-stall points scatter
# from polar to polar (benchmarks/rom_data_floor.py: there neighbouring-polar interpolation is no better cubic than
# linear), and their squared errors pulled the fit in the attached range.
#
# Hyper-parameters: Optuna TPE on the VALIDATION objective only (val CL + CD range-normalised MAPE, %; one member,
# seed 42, no refit; <= 60 s of CPU a trial), study rom_wing_fast (30 trials, two workers; command in
# conf/hparams_search/rom_optuna.yaml, table in reports/rom_sweep/README.md): width {48,64}, lr, weight_decay,
# epochs {100,200}, batch {256,512}, lbfgs_steps {250,500}, huber_delta. Kept: its best trial (below). The earlier
# sweeps (1200 epochs batch 128 + 3000 L-BFGS, ~20x the arithmetic a member) and what the shorter schedule costs in
# accuracy: docs/performance.md (ROM training), benchmarks/rom_budget.py.
defaults:
  - iteration2
  - _self_

name: wing_ensemble
inputs: [alpha_deg, camber, log_re]
re_coupling: input
lift_input: true
lift_cl_phys: true
positive_drag: true
width: 64
depth: 3
activation: tanh
linear_layers: 0
lr: 0.007620648010409119
lr_final: 3.0e-05
weight_decay: "7.669789261479209e-07"  # quoted: DVC rewrites a 16-17-digit float in dvc.lock a digit off (the stage
# then looked changed after every repro); the schema (ModelConfig) reads the string as this exact float
epochs: 200
lbfgs_steps: 500
lbfgs_tolerance: 1.0e-05
batch_size: 256
dtype: float32
lbfgs_dtype: float32
loss: huber
huber_delta: 0.04133336394315869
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
ensemble_workers: 0
