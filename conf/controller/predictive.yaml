# The objective controller on the curvature ahead (preview_s at the current speed), so the wing is in place when
# braking for a corner starts, despite its rate limits.
defaults:
  - objective
  - _self_
kind: predictive
preview_s: 0.8
