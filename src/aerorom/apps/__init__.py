"""Thin Hydra entry points, one per pipeline stage (console scripts ``aerorom-*``).

Each app module holds a ``run(cfg)`` that validates its config groups, calls one library function, logs and writes
its outputs, and ``main = hydra_app(run)``; the module docstring is the app's ``--help`` text. This package gives
them what they share:

- where the configs are: ``<checkout>/conf`` in a source checkout (so edits there apply), else the copy installed
  with the package (``pkg://aerorom.conf``), so a plain ``pip install .`` runs every app;
- the execution whitelist: configs may instantiate only this project's own Hydra callback (and Hydra's plugins);
  any other ``_target_`` (e.g. ``+hydra.callbacks.x._target_=os.system``) is refused before anything runs;
- user errors (a bad config value, a missing input, a malformed file) print one line and exit 1; set
  ``AEROROM_TRACEBACK=1`` (or ``hydra.verbose=true``) for the full traceback.
"""

from __future__ import annotations

import functools
import os
import sys
from collections.abc import Callable
from importlib import import_module
from pathlib import Path
from typing import Any

import hydra
from omegaconf import DictConfig, OmegaConf

#: Targets a config may instantiate: the multirun callback and the sweeps' sampler. Hydra's sweeper/launcher plugins
#: are trusted internally by Hydra itself.
EXECUTION_WHITELIST = [
    "aerorom.workflow.tracking.multirun.MultirunParentCallback",
    "aerorom.workflow.sweeps.ResumableTPESampler",
]
#: Errors a user causes and can fix from the message alone; anything else is a bug and keeps its traceback.
USER_ERRORS: tuple[type[BaseException], ...] = (ValueError, OSError, RuntimeError)
_SOURCE_CONF = Path(__file__).resolve().parents[3] / "conf"


def conf_dir() -> str:
    """The Hydra config directory: env ``AEROROM_CONF``, the checkout's ``conf/``, or the installed package copy."""
    override = os.environ.get("AEROROM_CONF")
    if override:
        return str(Path(override).resolve())
    if (_SOURCE_CONF / "config.yaml").is_file():
        return str(_SOURCE_CONF)
    return "pkg://aerorom.conf"


def _app_help(job_name: str) -> str:
    """An app's ``--help`` header: its module docstring (what it does, its main overrides)."""
    try:
        doc = import_module(f"aerorom.apps.{job_name}").__doc__ or ""
    except ImportError:
        doc = ""
    return doc.strip() or f"aerorom-{job_name}"


if not OmegaConf.has_resolver("aerorom_app_help"):
    OmegaConf.register_resolver("aerorom_app_help", _app_help)


def _wants_traceback() -> bool:
    """Full traceback when asked, and always when called from Python (``main(cfg)``: the caller handles it)."""
    if os.environ.get("AEROROM_TRACEBACK") or os.environ.get("HYDRA_FULL_ERROR") == "1":
        return True
    from hydra.core.hydra_config import HydraConfig

    return not HydraConfig.initialized() or bool(HydraConfig.get().verbose)


def check_root(cfg: DictConfig) -> Path:
    """``paths.root`` must be an existing project folder, checked before anything is written there.

    Every output (data, models, metrics, the MLflow store) lives under it; a mistyped root such as ``/`` would
    otherwise receive an ``mlflow.db`` before the app noticed that its inputs are missing.
    """
    root = Path(str(cfg.paths.root)).expanduser().resolve()
    if root == Path(root.anchor):
        raise ValueError(f"paths.root={cfg.paths.root!r} is the filesystem root; point it at a project folder")
    if not root.is_dir():
        raise ValueError(f"paths.root={cfg.paths.root!r} is not an existing folder ({root})")
    return root


def hydra_app(run: Callable[[DictConfig], Any]) -> Callable[[], Any]:
    """The console-script entry point of an app whose work is ``run(cfg)``."""

    @functools.wraps(run)
    def task(cfg: DictConfig) -> Any:
        try:
            check_root(cfg)
            return run(cfg)
        except USER_ERRORS as exc:
            if _wants_traceback():
                raise
            name = f"aerorom-{run.__module__.rsplit('.', 1)[-1]}"
            print(f"{name}: error: {exc}", file=sys.stderr)
            print(f"{name}: (set AEROROM_TRACEBACK=1 for the full traceback)", file=sys.stderr)
            sys.exit(1)

    return hydra.main(config_path=conf_dir(), config_name="config", execution_whitelist=EXECUTION_WHITELIST)(task)


def compose(*overrides: str) -> DictConfig:
    """The primary config as an app would see it, from outside an app (scripts, benchmarks, tests)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    if GlobalHydra.instance().is_initialized():  # inside a running app: compose in its context
        return hydra_compose(config_name="config", overrides=list(overrides))
    source = conf_dir()
    if source.startswith("pkg://"):
        from hydra import initialize_config_module

        context: Any = initialize_config_module(config_module=source.removeprefix("pkg://"))
    else:
        context = initialize_config_dir(config_dir=source)
    with context:
        return hydra_compose(config_name="config", overrides=list(overrides))


def vehicle_from_conf(name: str, plant: Any = None, **overrides: Any) -> Any:
    """``conf/vehicle/<name>.yaml`` (plus ``key=value`` overrides) as a built vehicle (``Vehicle``)."""
    from aerorom.config import to_schema
    from aerorom.simulation.vehicle import VehicleConfig, build_vehicle

    cfg = compose(f"vehicle={name}", *(f"vehicle.{k}={v}" for k, v in overrides.items()))
    return build_vehicle(to_schema(cfg.vehicle, VehicleConfig, "vehicle"), plant)
