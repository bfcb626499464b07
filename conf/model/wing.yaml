# The wing model the lap deploys (aero=rom, experiment=iteration4): one network distilled from the seed ensemble
# `wing_ensemble` (model.teacher; rom.train.distill_pirom). The ensemble's averaged answer is steadier than any one
# seed's (metrics/seeds/wing.json), but it costs five networks per query; this network is fitted to that answer at
# the data's points and at `distill_points` more spread uniformly over the envelope, so it carries the ensemble's
# accuracy at one member's cost (a single query ~2.5x and a batch ~4.5x faster; the report's throughput table).
# Same architecture and physics baseline as a member; the rows are the teacher's smooth answers, not XFOIL's
# scattered ones, so the loss is mse, and with 20,000+ rows a wider batch keeps an epoch short.
# Trained with dataset=wing after wing_ensemble (DVC stage `distill`); its val_* metrics are the teacher's held-out
# ones (it saw the teacher's answers at the val points), distill_gap_* its distance from the teacher.
defaults:
  - wing_ensemble
  - _self_

name: wing
teacher: wing_ensemble
distill_points: 20000
ensemble_size: 1
ensemble_workers: 1
refit_with_val: false
loss: mse
batch_size: 512
epochs: 600
lbfgs_steps: 2000
lr: 0.003
