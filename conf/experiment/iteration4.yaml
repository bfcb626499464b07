# @package _global_
# This project's next step: the wing-dataset ROM (models/wing) driving the predictive (preview) controller.
defaults:
  - override /model: wing
  - override /controller: predictive

experiment_name: iteration4
iteration: "4"

# the wing-dataset model (a seed ensemble of PI-ROMs: ensemble.json) decides; its envelope covers the circuits' Re
aero:
  model_dir: ${paths.models_dir}/wing
