# The 2026 rule as a baseline (a car with a front wing, vehicle=f1_2026): Corner Mode (the fixed setting) except in
# Straight Mode zones, where both flaps go to their low-drag stops (flap_min_deg, front_flap_min_deg) and back, each
# transition taking transition_s (press reports: about 0.4 s), closing so the flaps are closed at the braking point.
# Zones (the FIA sets them per circuit; here a stated rule on the car's own Corner Mode lap): runs of the racing line
# at full throttle with |lateral acceleration| <= zone_ay_max_mps2 for at least zone_min_length_m.
# partial: true is the wet mode, only the front flap opens.
defaults:
  - fixed
  - _self_
kind: two_mode
zone_ay_max_mps2: 10.0
zone_min_length_m: 250.0
transition_s: 0.4
partial: false
