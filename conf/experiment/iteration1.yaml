# @package _global_
# Source study iteration 1: residual ROM without lift input and without positive drag; curvature controller.
defaults:
  - override /model: iteration1
  - override /controller: curvature

experiment_name: iteration1
iteration: "1"

# the paper-dataset ROM of this iteration decides (the plant is the wing dataset's XFOIL table, as everywhere)
aero:
  model_dir: ${paths.models_dir}/${model.name}
