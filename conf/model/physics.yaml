# Physics-only model: thin-airfoil lift + drag polar fitted by least squares, no residual network. The floor to beat.
# Inherits refit_with_val: true, so the deployed least-squares fit uses train+val (all three training Re).
# Schema: aerorom.rom.train.ModelConfig (network keys are ignored when residual is false).
defaults:
  - iteration2
  - _self_

name: physics
residual: false
