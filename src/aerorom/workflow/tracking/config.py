"""The ``tracking`` config group, where the store is, and a config flattened into MLflow params."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from omegaconf import DictConfig, ListConfig, OmegaConf

from aerorom.config import require, to_schema
from aerorom.workflow.tracking.store import sqlite_path

PARENT_RUN_FILE = ".mlflow_parent_run.json"
REGISTERED_MODEL = "aerorom-pirom"
CHAMPION_ALIAS = "champion"


@dataclass
class TrackingConfig:
    """Schema of the ``tracking`` group (conf/tracking/*.yaml)."""

    enabled: bool = True
    uri: str = "sqlite:///mlflow.db"
    artifact_root: str = "mlartifacts"
    experiment_name: str = "aerorom"  # every stage run (filter by tags.stage, tags.iteration, tags.track)
    sweep_experiment_name: str = "aerorom-sweeps"  # Hydra multiruns: a parent run per sweep, its trials nested
    study_experiment_name: str = "study"  # one comparison run per iteration (written by aerorom-report)
    registered_model: str = REGISTERED_MODEL
    # register trained models: "auto" = single runs only (a sweep's trials are not deployed), "always", "never"
    register: str = "auto"

    def __post_init__(self) -> None:
        if self.enabled:
            require(bool(self.uri.strip()), "tracking.uri must not be empty when tracking.enabled is true")
            for key in ("experiment_name", "registered_model", "sweep_experiment_name", "study_experiment_name"):
                require(bool(getattr(self, key).strip()), f"tracking.{key} must not be empty")
        require(
            self.register in ("auto", "always", "never"),
            f"tracking.register must be auto|always|never, got {self.register!r}",
        )


#: What each experiment of the scheme holds (set as its description in the MLflow UI when it is created).
EXPERIMENT_DESCRIPTIONS = {
    "experiment_name": "Every aerorom stage run (data, prepare, train, evaluate, simulate, compare, report), one run "
    "per app invocation. Filter with tags.stage, tags.iteration, tags.track, tags.model_variant.",
    "sweep_experiment_name": "Hydra multiruns and Optuna sweeps: one parent run per sweep (best value and "
    "parameters), each job or trial nested under it.",
    "study_experiment_name": "The study side by side: one run per iteration (iteration1-4, fixed, drs) with its "
    "ROM's accuracy and speed and its laps (mean over the tracks all drove), a child run per track. Start here.",
}
#: MLflow creates this experiment in every new store; aerorom never logs to it and says so in its description.
MLFLOW_DEFAULT_EXPERIMENT = "Default"


# --------------------------------------------------------------------------------------------------------------
# config helpers


def tracking_config(cfg: DictConfig) -> TrackingConfig:
    """Validate ``cfg.tracking``; a missing group means tracking is off."""
    if "tracking" not in cfg or cfg.tracking is None:
        return TrackingConfig(enabled=False)
    return to_schema(cfg.tracking, TrackingConfig, "tracking")


def resolve_tracking_uri(uri: str) -> str:
    """Env ``MLFLOW_TRACKING_URI`` wins; a relative SQLite path is made absolute so every job hits the same file."""
    uri = os.environ.get("MLFLOW_TRACKING_URI") or uri
    db = sqlite_path(uri)
    if db is None:
        return uri
    db = db if db.is_absolute() else db.resolve()
    db.parent.mkdir(parents=True, exist_ok=True)
    return f"sqlite:///{db}"


def flatten_config(cfg: DictConfig | Mapping, prefix: str = "") -> dict[str, Any]:
    """Flatten a config into ``{"model.width": 64, ...}``; lists stay one value (JSON) so params stay few.

    Each leaf is resolved on its own, so one interpolation that cannot resolve here (e.g. a ``${hydra:...}`` read
    outside a Hydra app) is kept as its raw text instead of failing the whole run.
    """
    raw: Mapping[Any, Any] = OmegaConf.to_container(cfg, resolve=False) if isinstance(cfg, DictConfig) else cfg  # type: ignore[assignment]
    out: dict[str, Any] = {}
    for key in raw:
        name = f"{prefix}{key!s}"
        try:
            value = cfg[key]
        except Exception:  # an interpolation that cannot resolve outside its app
            value = raw[key]
        if isinstance(value, (DictConfig, Mapping)):
            out.update(flatten_config(value, prefix=f"{name}."))
        elif isinstance(value, (ListConfig, list, tuple)):
            out[name] = json.dumps(to_plain(value) if isinstance(value, ListConfig) else list(value), default=str)
        else:
            out[name] = value
    return out


def to_plain(node: Any) -> Any:
    """A config node as plain Python, resolved; unresolved (``${...}`` kept) if some interpolation cannot resolve."""
    try:
        return OmegaConf.to_container(node, resolve=True)
    except Exception:
        return OmegaConf.to_container(node, resolve=False)
