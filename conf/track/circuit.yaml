# A real circuit from paths.tracks_dir (TUMFTM racetrack database): track=circuit track.name=Spielberg
# line: raceline (minimum-curvature racing line, for lap times) | centerline
kind: circuit
name: Spielberg
line: raceline
# The racing lines are exact minimum-curvature splines (not noisy measurements): the default 0.3 m smoothing
# opens their apexes and makes laps 1.4-2.2 % too fast against TUM's reference; 0.02 m keeps the line.
smoothing_m: 0.02
closed: true
