# @package _global_
# This project's next step: the Optuna-tuned ROM driving the predictive (preview) controller.
defaults:
  - override /model: tuned
  - override /controller: predictive

experiment_name: iteration4
iteration: "4"
