# The source study's sprint (open track, ~600 m): straight to 100 m, slight curve to 200 m, a very tight curve for
# 120 m, then straighter and straighter (fully straight 400-500 m) to the finish. Starts at sim.start_speed_mps.
kind: sprint
name: sprint
