# One closed lap of a circle (closed-form checks): track=circle track.radius_m=R
# radius_m: 3 m (no car turns tighter) to 15915 m (a 100 km loop, the longest track accepted, as for track files:
# so a lap and its trace stay small; a larger radius is refused, naming track.radius_m)
kind: circle
name: circle
radius_m: 100.0
laps_closed: true
