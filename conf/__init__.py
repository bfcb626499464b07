# Hydra configs of aerorom (a package only so that a non-editable install ships them: pkg://aerorom.conf).
