# No tracking: apps run the same, their tracked_run logs nothing (e.g. quick local runs, benchmark loops).
enabled: false
uri: ""
artifact_root: ""
experiment_name: ${experiment_name}
registered_model: aerorom-pirom
