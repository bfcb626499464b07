# @package _global_
# One drive of the study (dvc.yaml runs an experiment's drives as one multirun, lap=sprint,Sakhir,...): the
# synthetic sprint, driven by the default car with the ODE reference integrator.
defaults:
  - override /track: sprint
  - override /vehicle: default

sim:
  method: ode
