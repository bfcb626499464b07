# @package _global_
# Source study iteration 3: the iteration-2 ROM driving the objective (lap-time / energy) controller.
defaults:
  - override /model: iteration2
  - override /controller: objective

experiment_name: iteration3
iteration: "3"

# the paper-dataset ROM of this iteration decides (the plant is the wing dataset's XFOIL table, as everywhere)
aero:
  model_dir: ${paths.models_dir}/${model.name}
