# @package _global_
# Source study iteration 2: residual ROM with the physics lift fed to the drag branch and positive drag; curvature controller.
defaults:
  - override /model: iteration2
  - override /controller: curvature

experiment_name: iteration2
iteration: "2"

# the paper-dataset ROM of this iteration decides (the plant is the wing dataset's XFOIL table, as everywhere)
aero:
  model_dir: ${paths.models_dir}/${model.name}
