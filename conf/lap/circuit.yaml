# @package _global_
# One drive of the study: a real circuit's racing line (shared/tracks), driven by the F1-like car with the fast QSS
# solver. The files beside this one name the circuit: lap=Sakhir is lap=circuit track.name=Sakhir.
defaults:
  - override /track: circuit
  - override /vehicle: f1

sim:
  method: qss
