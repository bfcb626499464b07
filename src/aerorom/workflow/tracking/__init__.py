"""MLflow tracking for every stage: one run per app invocation, one parent run per Hydra multirun, the registry.

- :mod:`.config`: the ``tracking`` group, the store's URI, a config flattened into params;
- :mod:`.store`: opening the store (checked, under a lock, a full disk named);
- :mod:`.provenance`: git commit, dataset hash and the tags of every run;
- :mod:`.runs`: ``with tracked_run(cfg, stage=...) as run`` (a :class:`NullRun` when ``tracking=none``);
- :mod:`.multirun`: the Hydra callback that makes a multirun one parent run;
- :mod:`.registry`: the PI-ROM as a registered pyfunc model and its ``champion`` alias.

Import from the modules themselves: this package imports none of them, so importing it (every app does) stays light.
"""
