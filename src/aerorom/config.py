"""Typed validation of Hydra configs: a wrong key or value fails at start with a message naming it.

Each config group has a dataclass schema defined next to the code that uses it. Apps call
``validate(cfg, {"dataset": DatasetConfig, ...})`` first thing; OmegaConf's structured merge rejects unknown keys
and mistyped values, and ``__post_init__`` checks of a schema reject out-of-range values.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, TypeVar

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

T = TypeVar("T")


class ConfigError(ValueError):
    """A config value is missing, unknown, mistyped or out of range; the message names it."""


def to_schema(node: Any, schema: type[T], where: str) -> T:
    """Check ``node`` (a DictConfig or mapping) against dataclass ``schema`` and return a schema instance."""
    try:
        if isinstance(node, DictConfig):
            # resolve against the whole config first: a detached merge cannot see e.g. ${paths.root}
            node = OmegaConf.to_container(node, resolve=True)
        merged = OmegaConf.merge(OmegaConf.structured(schema), node)
        obj = OmegaConf.to_object(merged)
    except OmegaConfBaseException as exc:
        key = getattr(exc, "full_key", None) or getattr(exc, "key", None)
        raise ConfigError(
            f"bad config in '{where}'"
            + (f" at '{where}.{key}'" if key else "")
            + f": {exc.msg if hasattr(exc, 'msg') else exc}"
        ) from None
    except (TypeError, ValueError) as exc:  # raised by a schema's __post_init__ range checks
        raise ConfigError(f"bad config in '{where}': {exc}") from None
    return obj  # type: ignore[return-value]  # OmegaConf.to_object of a structured schema is a schema instance


#: The primary config's top-level keys (conf/config.yaml: its groups and its own sections); any other is a typo or
#: an injection such as ``+callbacks._target_=...`` and is refused by :func:`check_root_keys`.
ROOT_KEYS = frozenset(
    {"paths", "dataset", "model", "track", "vehicle", "controller", "aero", "sim", "tracking"}  # its groups
    | {"seed", "experiment_name", "iteration", "evaluate", "publish", "compare", "report", "hydra"}  # its sections
)


def check_root_keys(cfg: DictConfig) -> None:
    """Refuse a top-level key the primary config does not define, naming it."""
    unknown = sorted(str(k) for k in cfg.keys() if k not in ROOT_KEYS)
    if unknown:
        raise ConfigError(
            f"unknown config key '{unknown[0]}' at the top level (known: {', '.join(sorted(ROOT_KEYS - {'hydra'}))})"
        )


def validate(cfg: DictConfig, schemas: Mapping[str, type]) -> dict[str, Any]:
    """Validate several groups of ``cfg`` at once; returns {group: schema instance}."""
    out: dict[str, Any] = {}
    for group, schema in schemas.items():
        if group not in cfg:
            raise ConfigError(f"config group '{group}' is missing")
        out[group] = to_schema(cfg[group], schema, group)
    return out


def require(condition: bool, message: str) -> None:
    """Range check for schema ``__post_init__``: raise a ValueError naming the bad value."""
    if not condition:
        raise ValueError(message)
