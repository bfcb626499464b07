# A real circuit from paths.tracks_dir (TUMFTM racetrack database): track=circuit track.name=Spielberg
# line: raceline (minimum-curvature racing line, for lap times) | centerline
kind: circuit
name: Spielberg
line: raceline
smoothing_m: 0.3
closed: true
