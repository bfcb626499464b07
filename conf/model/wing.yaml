# The active rear wing's section model, what the lap deploys: a seed ensemble on NACA m412, camber 0-6 %,
# Re 1.5e5-2e6, alpha -8..20 deg (into stall); trained with dataset=wing (DVC stage train@wing).
# Test/val hold out whole cambers or Reynolds numbers with training neighbours on both sides, so this is
# interpolation: ln Re is a hidden-layer input (re_coupling: input), not the affine extrapolation of `tuned`.
# The physics baseline fits the attached range only; the residual carries stall (depth 3, width 64, the physics CL
# in both branches).
# Seed ensemble (ensemble_size members: seeds seed, seed+1, ..., mean CL/CD; rom/ensemble.py). A fixed schedule keeps
# its last state, so a held-out run chooses nothing: one member (seed `seed`) is fitted on train and scored on val
# (the val_* metrics, as a sweep trial), and every member trains once on train+val (refit_with_val). The tasks run
# in a process each (ensemble_workers 0: three on two cores), each on one thread, the members in stacked pairs.
# All members are evaluated as one stacked network (rom.forward.Network), so a single query costs about one
# network's; an earlier design distilled the ensemble into one network, at 950 s of training (docs/performance.md).
# Selection: a deterministic fixed-length schedule (selection: fixed): Adam + cosine over `epochs`, then
# `lbfgs_steps` full-batch L-BFGS iterations; the last state is kept (no best-epoch jump between CPUs).
# Loss: huber (quadratic below huber_delta standardised units, linear above): XFOIL's post-stall points scatter
# from polar to polar (benchmarks/rom_data_floor.py: there neighbouring-polar interpolation is no better cubic than
# linear), and their squared errors pulled the fit in the attached range, where a cubic interpolant of the
# neighbouring polars was twice as accurate as the mse-trained ensemble.
#
# Hyper-parameters: Optuna TPE on the VALIDATION objective only (val CL + CD range-normalised MAPE, %; one member,
# seed 42, no refit), Hydra multirun `hparams_search=rom_optuna dataset=wing model=wing`, SQLite storage
# outputs/optuna/rom_wing.db (command in conf/hparams_search/rom_optuna.yaml), activation tanh, batch 128.
#   stage 1 (study rom_wing, 10 trials; mse, Adam only): width 64, depth 3, lr 4.28e-3, 600 epochs -> 0.433
#   stage 2 (rom_wing_stage2, width {64,96}, 1200 epochs): 1 trial, 0.463
#   stage 3 (rom_wing_stage3, mse, + L-BFGS steps {0,500,1000,2000}, width {64,96,128}, depth {2,3}): 9 trials,
#     best 0.382 (64 x 3, 600 epochs + 2000 L-BFGS). Until this stage the L-BFGS phase did nothing (torch's
#     default evaluation budget left its line search none; fixed in rom/train.py, tested).
#   stage 4 (rom_wing_stage4, huber, depth 3): width {64,96}, lr log[2e-3,8e-3], weight_decay log[1e-8,1e-5],
#     epochs {600,1200}, lbfgs_steps {500,1000,2000,3000}, huber_delta log[0.01,0.2]; 11 trials (5 random):
#       trial  width  lr       wd       epochs  lbfgs  delta   val obj
#        6     64     2.02e-3  1.05e-8  1200    3000   0.090   0.349   <- selected
#        8     64     2.04e-3  1.41e-8  1200    3000   0.054   0.373
#        3     64     2.68e-3  3.51e-8  1200    3000   0.015   0.374
#        1, 0  96     ~6e-3    ~1e-6    600     500/1000 0.010 0.388
#        9, 2, 5, 7, 10, 4 (lr ~ 8e-3, or 500 L-BFGS steps, or width 96 with delta 0.125)   0.399-0.458
#     One fit ~2.5 min alone on one core (4.4 min two side by side).
#   Seed spread (benchmarks/rom_seeds.py -> metrics/seeds/wing.json, seeds 42-46): held-out val objective
#   0.396 +- 0.033 (the sweep's 0.349 is seed 42's), against 0.445 +- 0.015 for the stage-1 configuration (mse,
#   Adam only). On test each member: CL MAE 0.00419 +- 0.00033 (was 0.00490 +- 0.00038), CD MAE 0.00057 +- 0.00009
#   (was 0.00048 +- 0.00003); the ensemble CL 0.00331 (was 0.00431), CD 0.00052 (was 0.00043). Validation ranks
#   this one better in CD as well (held-out val CD MAE 0.000560 against 0.000571), test does not: kept, as chosen
#   on validation; the long L-BFGS phase with almost no weight decay fits some seeds' post-stall drag tightly.
# Schedule (issue 23: the study in minutes): the float32 Adam phase at batch 128 kept (1200 epochs, now 900), then 500
# float64 L-BFGS iterations (not 3000), four members (not five). Measured on the wing test split against the model
# deployed before (five seeds distilled into one network, 3911 s of training: CL / CD MAE 0.00357 / 0.000512), four
# members trained on train+val, one core (reports/rom_budget/, docs/performance.md):
#   Adam epochs x batch   L-BFGS       test CL MAE   CD MAE     CPU s (4 members)
#   600 x 256 (f32)       1000 (f64)   0.00398       0.000387   1012 (two evaluations an iteration, as then)
#   600 x 256             2000         0.00455       0.000391   1052: more L-BFGS fits the post-stall scatter
#   600 x 128             500          0.00382       0.000356    410
#   1200 x 128            500          0.00336       0.000399    619   (deployed until the fifteenth landing)
# Then Adam fused (one kernel a step for all parameters: ~18 % less CPU a step, same accuracy: 1200 epochs gave CL /
# CD MAE 0.00336 / 0.000398), and shorter Adam phases, each the whole held-out + four-member fit (reports/rom_budget):
#   1200 x 128 fused      500          0.00336       0.000398
#    900 x 128 fused      500          0.00349       0.000372    (no worse than before in CL, CD, R^2)
#    750 x 128 fused      500          0.00374       0.000353    (within 5 % of before by 0.3 %: inside one
#                                                                  member's seed spread, so not a safe choice)
# Then the L-BFGS phase in float32 and 250 iterations (a float64 pass costs 2.5x: torch's float64 tanh takes 10.6 ns a
# value here against 4.4, the products twice as long), the same 900 fused Adam epochs (reports/rom_budget; CPU s of
# the whole fit on two workers):
#   L-BFGS              test CL MAE   CD MAE     R^2 CL / CD        CPU s   val objective
#   500 float64         0.00349       0.000372   0.99959 / 0.99774   571    0.412   (deployed until the eighteenth landing)
#   500 float32         0.00351       0.000374   0.99960 / 0.99773   452    0.410
#   250 float64         0.00352       0.000366   0.99959 / 0.99782   453    0.431
#   250 float32         0.00351       0.000366   0.99959 / 0.99783   378    0.431   <- deployed: the fastest within the
#                                                                                      bound; val within the seed spread
# The test split judged these budgets against the issue's bound (no worse than before); the val objectives differ by
# less than one seed's spread (+-0.033), and the held-out member's val figures are logged with the model.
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
lr: 0.002016697034062748
lr_final: 3.0e-05
weight_decay: "1.0535179945522698e-08"  # quoted: DVC rewrites a 17-digit float in dvc.lock a digit off (the stage
# then looked changed after every repro); the schema (ModelConfig) reads the string as this exact float
epochs: 900
lbfgs_steps: 250
batch_size: 128
dtype: float32
lbfgs_dtype: float32
loss: huber
huber_delta: 0.08993174882425575
cl_loss_weight: 1.0
cd_loss_weight: 1.0
eval_every: 20
attached_alpha_min_deg: -5.0
attached_alpha_max_deg: 10.0
selection: fixed
# the whole fixed-length schedule, as chosen (iteration1's early stop of the held-out run would shorten it)
patience: 0
refit_with_val: true
selection_window: 5
selection_tolerance: 0.02
ensemble_size: 4
ensemble_workers: 0
