"""Thin Hydra entry points, one per pipeline stage (console scripts ``aerorom-*``).

Each app module holds a ``run(cfg)`` that validates its config groups, calls one library function, logs and writes
its outputs, and ``main = hydra_app(run)``; the module docstring is the app's ``--help`` text. ``run`` imports the
library itself, not the module's top: ``--help``, a config error or a missing input answer in ~1 s, not ~8. This
package gives them what they share:

- where the configs are: ``<checkout>/conf`` in a source checkout (so edits there apply), else the copy installed
  with the package (``pkg://aerorom.conf``), so a plain ``pip install .`` runs every app;
- the execution whitelist: configs may instantiate only this project's own Hydra callbacks (and Hydra's plugins);
  any other ``_target_`` (e.g. ``+hydra.callbacks.x._target_=os.system``) is refused before anything runs, and so
  is an unknown top-level key (``+callbacks._target_=...``);
- no output in the filesystem root: every folder an app writes into (paths, run and sweep dirs, artifacts) and
  every file it writes (published metrics, the MLflow store) is checked before anything is written
  (:func:`check_outputs`; the run and sweep dirs by :class:`OutputGuard`, before Hydra creates them);
- user errors (a bad config value, a missing input, a malformed file, Hydra refusing an override or a target, a
  full disk) print one line and exit 1, also when Hydra itself raises them; set ``AEROROM_TRACEBACK=1`` (or
  ``hydra.verbose=true``) for the full traceback.
"""

from __future__ import annotations

import errno
import functools
import os
import sys
from collections.abc import Callable
from importlib import import_module
from pathlib import Path
from typing import Any

import hydra
from hydra import compose as hydra_compose
from hydra import initialize_config_dir, initialize_config_module
from hydra.core.global_hydra import GlobalHydra
from hydra.core.hydra_config import HydraConfig
from hydra.errors import HydraException
from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from aerorom import io
from aerorom.config import check_root_keys, to_schema
from aerorom.workflow.tracking.store import exception_chain

#: Targets a config may instantiate: the output guard, the multirun callback, the sweeps' sampler and sweeper.
#: Hydra's own sweeper/launcher plugins are trusted internally by Hydra itself.
EXECUTION_WHITELIST = [
    "aerorom.apps.OutputGuard",
    "aerorom.workflow.tracking.multirun.MultirunParentCallback",
    "aerorom.workflow.sweeps.ResumableTPESampler",
]
#: Errors a user causes and can fix from the message alone; anything else is a bug and keeps its traceback.
USER_ERRORS: tuple[type[BaseException], ...] = (
    ValueError,
    OSError,
    RuntimeError,
    HydraException,  # an override Hydra cannot apply, a target outside the whitelist
    OmegaConfBaseException,  # an interpolation that does not resolve
)
#: Folders and files an app may write (beside ``paths.root``, the MLflow store and Hydra's run and sweep dirs).
WRITTEN_DIRS = (
    "paths.data_dir",
    "paths.raw_dir",
    "paths.processed_dir",
    "paths.models_dir",
    "paths.reports_dir",
    "paths.metrics_dir",
    "publish.plots_dir",
    "compare.out_dir",
    "tracking.artifact_root",
)
WRITTEN_FILES = ("publish.metrics_file", "publish.trace_file", "compare.metrics_file")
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
# a multirun job's folder under the sweep dir (hydra.sweep.subdir in conf/config.yaml): its job number, or the next
# free one when a resumed sweep's earlier folders hold that number (io.claim_numbered_folder)
if not OmegaConf.has_resolver("aerorom_job_folder"):
    OmegaConf.register_resolver("aerorom_job_folder", lambda parent, num: io.claim_numbered_folder(parent, num))


#: The user's own HYDRA_FULL_ERROR while a console script runs (it sets the variable so that Hydra re-raises)
_user_full_error: str | None = None


def _asked_for_traceback() -> bool:
    """``AEROROM_TRACEBACK=1``, the user's ``HYDRA_FULL_ERROR=1`` or ``hydra.verbose=true``."""
    full_error = _user_full_error if _user_full_error is not None else os.environ.get("HYDRA_FULL_ERROR")
    if os.environ.get("AEROROM_TRACEBACK") or full_error == "1":
        return True
    return HydraConfig.initialized() and bool(HydraConfig.get().verbose)


def check_root(cfg: DictConfig) -> None:
    """``paths.root`` must be an existing project folder, checked before anything is written there.

    Every output (data, models, metrics, the MLflow store) lives under it; a mistyped root such as ``/`` would
    otherwise receive an ``mlflow.db`` before the app noticed that its inputs are missing.
    """
    root = Path(str(cfg.paths.root)).expanduser().resolve()
    if root == Path(root.anchor):
        raise ValueError(f"paths.root={cfg.paths.root!r} is the filesystem root; point it at a project folder")
    if not root.is_dir():
        raise ValueError(f"paths.root={cfg.paths.root!r} is not an existing folder ({root})")


def _refuse_root_output(key: str, value: object, is_dir: bool) -> None:
    """A folder an app writes into must not be the filesystem root, nor may a file it writes sit directly in it."""
    path = Path(str(value)).expanduser().resolve()
    top = Path(path.anchor)
    if path == top or (not is_dir and path.parent == top):
        where = "is" if path == top else "writes into"
        raise ValueError(f"{key}={value!r} {where} the filesystem root; point it at a project folder")


def check_outputs(cfg: DictConfig) -> None:
    """Every folder and file an app writes (:data:`WRITTEN_DIRS`, :data:`WRITTEN_FILES`, the SQLite MLflow store)
    stays out of the filesystem root; unset keys (``null``, or absent in this app's config) are skipped."""
    for keys, is_dir in ((WRITTEN_DIRS, True), (WRITTEN_FILES, False)):
        for key in keys:
            value = OmegaConf.select(cfg, key, default=None, throw_on_resolution_failure=False)
            if value not in (None, ""):
                _refuse_root_output(key, value, is_dir)
    uri = str(OmegaConf.select(cfg, "tracking.uri", default="", throw_on_resolution_failure=False) or "")
    if uri.startswith("sqlite:///") and OmegaConf.select(cfg, "tracking.enabled", default=False):
        _refuse_root_output("tracking.uri", uri.removeprefix("sqlite:///"), is_dir=False)


class OutputRefused(BaseException):
    """:class:`OutputGuard`'s refusal. Hydra turns a callback's ``Exception`` into a warning and goes on; only a
    ``BaseException`` stops the run. The console script prints it like any user error."""


class OutputGuard(Callback):
    """Hydra callback: the run dir (single run) or sweep dir (multirun) must not be the filesystem root, checked
    before Hydra creates it and writes its ``.hydra/`` folder there."""

    def _check(self, config: DictConfig, key: str) -> None:
        HydraConfig.instance().set_config(config)  # what Hydra does next; ${hydra:job.name} in the dir needs it
        try:
            _refuse_root_output(key, OmegaConf.select(config, key), is_dir=True)
        except ValueError as exc:
            raise OutputRefused(exc) from None

    def on_run_start(self, config: DictConfig, **kwargs: Any) -> None:
        self._check(config, "hydra.run.dir")

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        self._check(config, "hydra.sweep.dir")


def error_line(exc: BaseException) -> str | None:
    """The one line an app prints for ``exc``: a full disk (anywhere in its chain) as ``no space left on device:
    <path>``, a user error as its message on one line; None for a bug (it keeps its traceback)."""
    for link in exception_chain(exc):
        if isinstance(link, OSError) and link.errno == errno.ENOSPC:
            return "no space left on device" + (f": {link.filename}" if link.filename else "")
    if isinstance(exc, USER_ERRORS):
        return " ".join(line.strip() for line in str(exc).splitlines() if line.strip())
    return None


def _report(name: str, exc: BaseException) -> None:
    line = error_line(exc)
    if line is None:
        raise exc
    print(f"{name}: error: {line}", file=sys.stderr)
    print(f"{name}: (set AEROROM_TRACEBACK=1 for the full traceback)", file=sys.stderr)
    sys.exit(1)


def hydra_app(run: Callable[[DictConfig], Any]) -> Callable[..., Any]:
    """The console-script entry point of an app whose work is ``run(cfg)``.

    ``main()`` (the console script) reports user errors in one line, also those Hydra raises before or around the
    task (a refused target, an override it cannot apply, a sweep's search-space change): Hydra is asked to re-raise
    instead of printing its own traceback. ``main(cfg)`` (from Python) raises them.
    """
    name = f"aerorom-{run.__module__.rsplit('.', 1)[-1]}"

    @functools.wraps(run)
    def task(cfg: DictConfig) -> Any:
        try:
            check_root_keys(cfg)
            check_root(cfg)
            check_outputs(cfg)
            return run(cfg)
        except Exception as exc:
            if _asked_for_traceback() or not HydraConfig.initialized():  # main(cfg) from Python: the caller handles it
                raise
            _report(name, exc)

    hydra_main = hydra.main(config_path=conf_dir(), config_name="config", execution_whitelist=EXECUTION_WHITELIST)(task)

    @functools.wraps(run)
    def main(cfg: DictConfig | None = None) -> Any:
        global _user_full_error
        if cfg is not None:
            return hydra_main(cfg)
        _user_full_error = os.environ.get("HYDRA_FULL_ERROR", "")
        os.environ["HYDRA_FULL_ERROR"] = "1"  # Hydra re-raises; the one-line form is printed here
        try:
            return hydra_main()
        except OutputRefused as refused:
            _report(name, refused.args[0])
        except Exception as exc:
            if _asked_for_traceback():
                raise
            _report(name, exc)
        finally:
            if _user_full_error:
                os.environ["HYDRA_FULL_ERROR"] = _user_full_error
            else:
                os.environ.pop("HYDRA_FULL_ERROR", None)
            _user_full_error = None

    return main


def compose(*overrides: str) -> DictConfig:
    """The primary config as an app would see it, from outside an app (scripts, benchmarks, tests)."""
    if GlobalHydra.instance().is_initialized():  # inside a running app: compose in its context
        return hydra_compose(config_name="config", overrides=list(overrides))
    source = conf_dir()
    if source.startswith("pkg://"):
        context: Any = initialize_config_module(config_module=source.removeprefix("pkg://"))
    else:
        context = initialize_config_dir(config_dir=source)
    with context:
        return hydra_compose(config_name="config", overrides=list(overrides))


def vehicle_from_conf(name: str, plant: Any = None, **overrides: Any) -> Any:
    """``conf/vehicle/<name>.yaml`` (plus ``key=value`` overrides) as a built vehicle (``Vehicle``)."""
    from aerorom.simulation.vehicle import VehicleConfig, build_vehicle

    cfg = compose(f"vehicle={name}", *(f"vehicle.{k}={v}" for k, v in overrides.items()))
    return build_vehicle(to_schema(cfg.vehicle, VehicleConfig, "vehicle"), plant)
