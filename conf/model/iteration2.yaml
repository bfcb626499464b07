# Iteration 2 of the source study (the default model): iteration 1's network and training, but the drag residual
# also sees the physics CL, and it is a multiplicative factor exp(r) on the drag polar, so CD > 0 everywhere.
# Schema: aerorom.rom.train.ModelConfig.
defaults:
  - iteration1
  - _self_

name: iteration2
lift_input: true
positive_drag: true
