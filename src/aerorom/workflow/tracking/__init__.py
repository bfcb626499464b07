"""MLflow tracking for every stage: one run per app invocation, one parent run per Hydra multirun, the registry.

- :mod:`.config`: the ``tracking`` group, the store's URI, a config flattened into params;
- :mod:`.provenance`: git commit, dataset hash and the tags of every run;
- :mod:`.runs`: ``with tracked_run(cfg, stage=...) as run`` (a :class:`NullRun` when ``tracking=none``);
- :mod:`.multirun`: the Hydra callback that makes a multirun one parent run;
- :mod:`.registry`: the PI-ROM as a registered pyfunc model and its ``champion`` alias.

MLflow's pyfunc and Hydra's callback base are imported only by the modules that need them, so importing this
package (every app does) stays light: the names below load their module on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "TrackingConfig": "config",
    "tracking_config": "config",
    "resolve_tracking_uri": "config",
    "flatten_config": "config",
    "to_plain": "config",
    "REGISTERED_MODEL": "config",
    "CHAMPION_ALIAS": "config",
    "git_commit": "provenance",
    "dataset_hash": "provenance",
    "run_tags": "provenance",
    "tracked_run": "runs",
    "MlflowRun": "runs",
    "NullRun": "runs",
    "MultirunParentCallback": "multirun",
    "PIROMPyfunc": "registry",
    "log_pirom_model": "registry",
    "promote_champion": "registry",
    "load_champion": "registry",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
