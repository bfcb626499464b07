"""The ``tracking`` config group, where the store is, and a config flattened into MLflow params."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, ListConfig, OmegaConf

from aerorom.config import require, to_schema

PARENT_RUN_FILE = ".mlflow_parent_run.json"
REGISTERED_MODEL = "aerorom-pirom"
CHAMPION_ALIAS = "champion"
PYFUNC_INPUTS = ("alpha_deg", "camber", "re")


@dataclass
class TrackingConfig:
    """Schema of the ``tracking`` group (conf/tracking/*.yaml)."""

    enabled: bool = True
    uri: str = "sqlite:///mlflow.db"
    artifact_root: str = "mlartifacts"
    experiment_name: str = "default"
    registered_model: str = REGISTERED_MODEL

    def __post_init__(self) -> None:
        if self.enabled:
            require(bool(self.uri.strip()), "tracking.uri must not be empty when tracking.enabled is true")
            require(bool(self.experiment_name.strip()), "tracking.experiment_name must not be empty")
            require(bool(self.registered_model.strip()), "tracking.registered_model must not be empty")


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
    prefix = "sqlite:///"
    if uri.startswith(prefix):
        db = Path(uri[len(prefix) :])
        if not db.is_absolute():
            db = db.resolve()
        db.parent.mkdir(parents=True, exist_ok=True)
        return prefix + str(db)
    return uri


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


def param_value(value: Any, limit: int) -> str:
    text = "None" if value is None else str(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
