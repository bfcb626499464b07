# The wing model the lap deploys (aero=rom, experiment=iteration4): one network distilled from the seed ensemble
# `wing_ensemble` (model.teacher; rom.train.distill_pirom). The ensemble's averaged answer is steadier than any one
# seed's (metrics/seeds/wing.json), but it costs five networks per query; this network is fitted to that answer at
# the data's points and at `distill_points` more spread uniformly over the envelope, so it carries the ensemble's
# accuracy at less than one member's cost (the report's throughput table).
# A member's depth, activation and physics baseline, narrower (below); the rows are the teacher's smooth answers, not
# XFOIL's scattered ones, so the loss is mse. Width 48, not the teacher's 64 (a student need not copy its teacher's
# shape): 42 % fewer operations per query; chosen on the distillation gap (the student's distance from its teacher
# over the distillation rows; the test split played no part). Schedule: the previous one (float64, 600 epochs at
# batch 512 + 2000 L-BFGS steps, 20,000 uniform points): the short float32 one (100 + 300, 6000 points) left the
# student 2x its teacher's test CL error (reports/rom_budget/, docs/performance.md).
# Trained with dataset=wing after wing_ensemble (DVC stage `distill`); its val_* metrics are the teacher's held-out
# ones (it saw the teacher's answers at the val points), distill_gap_* its distance from the teacher.
defaults:
  - wing_ensemble
  - _self_

name: wing
teacher: wing_ensemble
width: 48
distill_points: 20000
ensemble_size: 1
ensemble_workers: 1
refit_with_val: false
loss: mse
batch_size: 512
epochs: 600
lbfgs_steps: 2000
lbfgs_tolerance: 0.0
dtype: float64
lbfgs_dtype: float64
lr: 0.003
