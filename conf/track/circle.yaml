# One closed lap of a circle (closed-form checks): track=circle track.radius_m=R
kind: circle
name: circle
radius_m: 100.0
laps_closed: true
