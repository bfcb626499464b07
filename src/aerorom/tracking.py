"""MLflow tracking for every stage: one run per app invocation, one parent run per Hydra multirun.

Apps wrap their work in ``with tracked_run(cfg, stage="train") as run:``. The run logs the flattened, resolved
config as params, the tags users filter on in the MLflow UI (experiment, iteration, stage, git commit, dataset
hash) and the resolved config as an artifact. Inside a Hydra multirun the run becomes a child of the sweep's
parent run, which :class:`MultirunParentCallback` opens at ``on_multirun_start`` and records in a file in the sweep
directory, so jobs run in the same process (basic launcher) and in worker processes (joblib launcher) find it.

``tracking=none`` gives a :class:`NullRun`: the same methods, logging nothing, so apps need no branches.
"""

from __future__ import annotations

import atexit
import hashlib
import json
import math
import os
import subprocess
import sys
import time
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from numbers import Real
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from hydra.experimental.callback import Callback
from mlflow.pyfunc import PythonModel
from omegaconf import DictConfig, ListConfig, OmegaConf

from aerorom import io
from aerorom.config import ConfigError, require, to_schema

PARENT_RUN_FILE = ".mlflow_parent_run.json"
REGISTERED_MODEL = "aerorom-pirom"
CHAMPION_ALIAS = "champion"
PYFUNC_INPUTS = ("alpha_deg", "camber", "re")
_PARAM_CHUNK = 100  # MLflow accepts at most 100 params per batch request
_METRIC_CHUNK = 1000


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
        db = Path(uri[len(prefix):])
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
    raw = OmegaConf.to_container(cfg, resolve=False) if isinstance(cfg, DictConfig) else cfg
    out: dict[str, Any] = {}
    for key in raw:
        name = f"{prefix}{key}"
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


def _param_value(value: Any, limit: int) -> str:
    text = "None" if value is None else str(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


# --------------------------------------------------------------------------------------------------------------
# tags


def git_commit(repo_dir: str | os.PathLike | None = None) -> str:
    """The commit the code runs at (``+dirty`` if the tree has changes); ``unknown`` outside a git checkout."""
    where = Path(repo_dir) if repo_dir else Path(__file__).resolve().parent
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=where, capture_output=True, text=True, timeout=10)
        if sha.returncode != 0:
            return "unknown"
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=where,
                               capture_output=True, text=True, timeout=10)
        return sha.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def dataset_name(cfg: DictConfig) -> str | None:
    """``dataset.name``, else the Hydra choice of the dataset group (None when neither is known)."""
    dataset = cfg.get("dataset") if isinstance(cfg, DictConfig) else None
    if isinstance(dataset, DictConfig) and dataset.get("name"):
        return str(dataset.name)
    return _hydra_choice("dataset")


def dataset_hash(processed_dir: str | os.PathLike) -> str:
    """SHA-256 (first 16 hex digits) over the names and bytes of the processed dataset's CSV files.

    The same data gives the same hash on any machine, so runs trained on different data are told apart.
    Returns ``none`` when the dataset has not been prepared yet (e.g. the data stage itself).
    """
    folder = Path(processed_dir)
    files = sorted(folder.glob("*.csv")) if folder.is_dir() else []
    if not files:
        return "none"
    digest = hashlib.sha256()
    for path in files:
        digest.update(path.name.encode())
        digest.update(b"\0")
        with path.open("rb") as handle:
            for block in iter(lambda: handle.read(1 << 20), b""):
                digest.update(block)
    return digest.hexdigest()[:16]


def run_tags(cfg: DictConfig, stage: str) -> dict[str, str]:
    """The tags every run carries, so the MLflow UI can filter and group by them."""
    name = dataset_name(cfg)
    processed_root = OmegaConf.select(cfg, "paths.processed_dir", default=None)
    data_hash = dataset_hash(Path(processed_root) / name) if processed_root and name else "none"
    commit = git_commit()
    return {
        "experiment": str(cfg.get("experiment_name", "default")),
        "iteration": str(cfg.get("iteration", "none")),
        "stage": stage,
        "git_commit": commit,
        "mlflow.source.git.commit": commit.removesuffix("+dirty"),
        "dataset": str(name or "none"),
        "dataset_hash": data_hash,
        "model_variant": str(OmegaConf.select(cfg, "model.name", default="none")),
        "seed": str(cfg.get("seed", "none")),
    }


# --------------------------------------------------------------------------------------------------------------
# Hydra context


def _hydra_config() -> Any | None:
    try:
        from hydra.core.hydra_config import HydraConfig

        return HydraConfig.get() if HydraConfig.initialized() else None
    except Exception:
        return None


def _hydra_choice(group: str) -> str | None:
    hydra_cfg = _hydra_config()
    if hydra_cfg is None:
        return None
    choice = hydra_cfg.runtime.choices.get(group)
    return str(choice) if choice else None


def _sweep_dir_of_job() -> Path | None:
    """The sweep directory when this process runs a Hydra multirun job, else None."""
    hydra_cfg = _hydra_config()
    if hydra_cfg is None:
        return None
    try:
        from hydra.types import RunMode

        if hydra_cfg.mode != RunMode.MULTIRUN:
            return None
        return Path(str(hydra_cfg.sweep.dir)).resolve()
    except Exception:
        return None


def _job_label() -> str | None:
    hydra_cfg = _hydra_config()
    if hydra_cfg is None:
        return None
    try:
        label = hydra_cfg.job.override_dirname
        return str(label) if label else None
    except Exception:
        return None


def parent_run_of_job() -> dict[str, str] | None:
    """``{"run_id", "experiment_id", "uri"}`` of the multirun parent, or None for a single run."""
    sweep_dir = _sweep_dir_of_job()
    if sweep_dir is not None and (sweep_dir / PARENT_RUN_FILE).is_file():
        return json.loads((sweep_dir / PARENT_RUN_FILE).read_text())
    return None


# --------------------------------------------------------------------------------------------------------------
# runs


class NullRun:
    """What ``tracking=none`` returns: every logging call is accepted and dropped (a user option, not a mock)."""

    run_id: str | None = None
    experiment_id: str | None = None
    tracking_uri: str | None = None
    registered_model = REGISTERED_MODEL
    enabled = False

    def log_params(self, params: Mapping[str, Any]) -> None:
        pass

    def log_metrics(self, metrics: Mapping[str, Any], step: int | None = None) -> None:
        _check_metrics(metrics)

    def log_artifact(self, path: str | os.PathLike, artifact_path: str | None = None) -> None:
        pass

    def log_artifacts(self, directory: str | os.PathLike, artifact_path: str | None = None) -> None:
        pass

    def log_dict(self, obj: Any, artifact_file: str) -> None:
        pass

    def log_figure(self, figure: Any, artifact_file: str) -> None:
        pass

    def set_tags(self, tags: Mapping[str, Any]) -> None:
        pass


def _check_metrics(metrics: Mapping[str, Any]) -> dict[str, float]:
    """Metrics must be real numbers (NaN allowed: it marks a failed measurement); the error names the key."""
    out = {}
    for key, value in metrics.items():
        if hasattr(value, "item") and getattr(value, "ndim", None) == 0:
            value = value.item()  # NumPy scalar
        if isinstance(value, bool) or not isinstance(value, Real):
            raise TypeError(f"metric '{key}' must be a number, got {type(value).__name__}: {value!r}")
        out[str(key)] = float(value)
    return out


class MlflowRun:
    """One MLflow run, driven through an explicit ``MlflowClient`` (no fluent global state to leak between jobs)."""

    enabled = True

    def __init__(self, client: Any, run_id: str, experiment_id: str, tracking_uri: str,
                 registered_model: str = REGISTERED_MODEL) -> None:
        self.client = client
        self.run_id = run_id
        self.experiment_id = experiment_id
        self.tracking_uri = tracking_uri
        self.registered_model = registered_model  # the registry name log_pirom_model uses (tracking.registered_model)

    def log_params(self, params: Mapping[str, Any]) -> None:
        from mlflow.entities import Param
        from mlflow.utils.validation import MAX_ENTITY_KEY_LENGTH, MAX_PARAM_VAL_LENGTH

        items = [Param(str(k)[:MAX_ENTITY_KEY_LENGTH], _param_value(v, MAX_PARAM_VAL_LENGTH))
                 for k, v in params.items()]
        for start in range(0, len(items), _PARAM_CHUNK):
            self.client.log_batch(self.run_id, params=items[start:start + _PARAM_CHUNK])

    def log_metrics(self, metrics: Mapping[str, Any], step: int | None = None) -> None:
        from mlflow.entities import Metric

        stamp = int(time.time() * 1000)
        items = [Metric(k, v, stamp, step or 0) for k, v in _check_metrics(metrics).items()]
        for start in range(0, len(items), _METRIC_CHUNK):
            self.client.log_batch(self.run_id, metrics=items[start:start + _METRIC_CHUNK])

    def log_artifact(self, path: str | os.PathLike, artifact_path: str | None = None) -> None:
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"artifact to log does not exist: {path}")
        if path.is_dir():
            self.client.log_artifacts(self.run_id, str(path), artifact_path)
        else:
            self.client.log_artifact(self.run_id, str(path), artifact_path)

    def log_artifacts(self, directory: str | os.PathLike, artifact_path: str | None = None) -> None:
        directory = Path(directory)
        if not directory.is_dir():
            raise NotADirectoryError(f"artifact directory to log does not exist: {directory}")
        self.client.log_artifacts(self.run_id, str(directory), artifact_path)

    def log_dict(self, obj: Any, artifact_file: str) -> None:
        self.client.log_dict(self.run_id, obj, artifact_file)

    def log_figure(self, figure: Any, artifact_file: str) -> None:
        self.client.log_figure(self.run_id, figure, artifact_file)

    def set_tags(self, tags: Mapping[str, Any]) -> None:
        from mlflow.entities import RunTag

        items = [RunTag(str(k), str(v)) for k, v in tags.items()]
        for start in range(0, len(items), _PARAM_CHUNK):
            self.client.log_batch(self.run_id, tags=items[start:start + _PARAM_CHUNK])


def _client(tcfg: TrackingConfig) -> tuple[Any, str]:
    from mlflow.tracking import MlflowClient

    uri = resolve_tracking_uri(tcfg.uri)
    return MlflowClient(tracking_uri=uri, registry_uri=uri), uri


def experiment_id_for(client: Any, name: str, artifact_root: str) -> str:
    """Get or create the MLflow experiment; artifacts go under ``artifact_root`` (not the cwd's ./mlruns)."""
    found = client.get_experiment_by_name(name)
    if found is not None:
        return found.experiment_id
    location = Path(artifact_root).resolve() / name
    try:
        return client.create_experiment(name, artifact_location=location.as_uri())
    except Exception:
        # another worker process created it between our look-up and create
        found = client.get_experiment_by_name(name)
        if found is None:
            raise
        return found.experiment_id


@contextmanager
def tracked_run(cfg: DictConfig, stage: str, run_name: str | None = None) -> Iterator[MlflowRun | NullRun]:
    """Open an MLflow run for one stage invocation (child of the multirun parent inside a Hydra multirun).

    The run ends FINISHED when the block completes and FAILED (re-raising) when it raises.
    """
    tcfg = tracking_config(cfg)
    if not tcfg.enabled:
        yield NullRun()
        return
    parent = parent_run_of_job()
    client, uri = _client(tcfg)
    if parent is not None and parent.get("uri") == uri:
        experiment_id = parent["experiment_id"]  # children sit with their parent so the UI nests them
    else:
        parent = None
        experiment_id = experiment_id_for(client, tcfg.experiment_name, tcfg.artifact_root)
    tags = run_tags(cfg, stage)
    if parent is not None:
        tags["mlflow.parentRunId"] = parent["run_id"]
    label = _job_label()
    name = run_name or (f"{stage}:{label}" if label else f"{stage}:{tags['experiment']}")
    created = client.create_run(experiment_id, run_name=name[:250], tags=tags)
    run = MlflowRun(client, created.info.run_id, experiment_id, uri, tcfg.registered_model)
    try:
        run.log_params(flatten_config(cfg))
        run.log_dict(to_plain(cfg), "config/resolved_config.yaml")
        yield run
    except BaseException:
        client.set_terminated(run.run_id, "FAILED")
        raise
    client.set_terminated(run.run_id, "FINISHED")


# --------------------------------------------------------------------------------------------------------------
# multirun parent (Hydra callback)


class MultirunParentCallback(Callback):
    """Hydra callback: a multirun is one MLflow parent run; each job's ``tracked_run`` becomes its child.

    The parent's id is written to ``<sweep dir>/.mlflow_parent_run.json``, which jobs read whether they run in this
    process (basic launcher) or in worker processes (joblib launcher), with no process-global state.
    """

    def __init__(self) -> None:
        self._run: MlflowRun | None = None
        self._sweep_dir: Path | None = None

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        tcfg = tracking_config(config)
        if not tcfg.enabled:
            return
        client, uri = _client(tcfg)
        experiment_id = experiment_id_for(client, tcfg.experiment_name, tcfg.artifact_root)
        overrides = list(OmegaConf.select(config, "hydra.overrides.task", default=[]) or [])
        job_name = str(OmegaConf.select(config, "hydra.job.name", default="multirun"))
        tags = run_tags(config, stage="multirun")
        tags["sweep_overrides"] = " ".join(overrides)[:5000]
        sweeper = OmegaConf.select(config, "hydra.sweeper._target_", default="")
        tags["sweeper"] = str(sweeper)
        created = client.create_run(experiment_id, run_name=f"multirun:{job_name}", tags=tags)
        self._run = MlflowRun(client, created.info.run_id, experiment_id, uri)
        params = OmegaConf.select(config, "hydra.sweeper.params", default=None)
        if params:
            self._run.log_params({f"search.{k}": v for k, v in flatten_config(params).items()})
        self._sweep_dir = Path(str(config.hydra.sweep.dir)).resolve()
        io.write_json(self._sweep_dir / PARENT_RUN_FILE,
                      {"run_id": self._run.run_id, "experiment_id": experiment_id, "uri": uri})
        # a failing job or Ctrl-C skips on_multirun_end: the parent must not stay RUNNING forever
        atexit.register(self._end_unfinished)

    def _end_unfinished(self) -> None:
        if self._run is not None:
            self._run.client.set_terminated(self._run.run_id, "FAILED")
            self._run = None

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        if self._run is None:
            return
        # Hydra calls this from a `finally`: an exception in flight means a failed job or Ctrl-C
        in_flight = sys.exc_info()[1]
        status = "FINISHED" if in_flight is None else ("KILLED" if isinstance(in_flight, KeyboardInterrupt) else "FAILED")
        try:
            for name in ("optimization_results.yaml", "multirun.yaml"):
                path = self._sweep_dir / name if self._sweep_dir else None
                if path is not None and path.is_file():
                    self._run.log_artifact(path, "sweep")
            self._log_best_child()
        finally:
            self._run.client.set_terminated(self._run.run_id, status)
            self._run = None
            atexit.unregister(self._end_unfinished)

    def _log_best_child(self) -> None:
        """Copy the sweep's objective (from optimization_results.yaml) onto the parent for one-glance comparison."""
        path = self._sweep_dir / "optimization_results.yaml" if self._sweep_dir else None
        if path is None or not path.is_file():
            return
        results = OmegaConf.load(path)
        best = results.get("best_value")
        if isinstance(best, (int, float)) and not isinstance(best, bool):
            self._run.log_metrics({"best_objective": float(best)})
        if results.get("best_params"):
            self._run.set_tags({f"best.{k}": v for k, v in flatten_config(results.best_params).items()})


# --------------------------------------------------------------------------------------------------------------
# model registry


class PIROMPyfunc(PythonModel):
    """MLflow pyfunc wrapper: DataFrame (alpha_deg, camber, re) -> DataFrame (cl, cd) via ``PIROM.predict``."""

    def load_context(self, context: Any) -> None:
        from aerorom.rom import PIROM

        self.rom = PIROM.load(context.artifacts["pirom"])

    def predict(self, context: Any, model_input: pd.DataFrame, params: dict | None = None) -> pd.DataFrame:
        if not isinstance(model_input, pd.DataFrame):
            model_input = pd.DataFrame(model_input)
        missing = [c for c in PYFUNC_INPUTS if c not in model_input.columns]
        if missing:
            raise ValueError(f"model input lacks column(s) {missing}; expected columns {list(PYFUNC_INPUTS)}")
        args = [model_input[c].to_numpy(dtype=float) for c in PYFUNC_INPUTS]
        cl, cd = self.rom.predict(*args)
        return pd.DataFrame({"cl": np.asarray(cl, dtype=float), "cd": np.asarray(cd, dtype=float)},
                            index=model_input.index)


@contextmanager
def _fluent_uri(uri: str) -> Iterator[None]:
    """Point MLflow's fluent API (needed by pyfunc.log_model / load_model) at ``uri`` for one block only.

    ``mlflow.set_tracking_uri`` also writes ``MLFLOW_TRACKING_URI`` into the environment, which would silently
    redirect every later run of this process (a basic-launcher multirun, a test session): restore it all after.
    """
    import mlflow
    import mlflow.tracking._model_registry.utils as registry_utils
    import mlflow.tracking._tracking_service.utils as tracking_utils

    saved_env = {k: os.environ.get(k) for k in ("MLFLOW_TRACKING_URI", "MLFLOW_REGISTRY_URI")}
    saved = (getattr(tracking_utils, "_tracking_uri", None), getattr(registry_utils, "_registry_uri", None))
    mlflow.set_tracking_uri(uri)
    mlflow.set_registry_uri(uri)
    try:
        yield
    finally:
        tracking_utils._tracking_uri, registry_utils._registry_uri = saved
        for key, value in saved_env.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def _pyfunc_signature() -> Any:
    from mlflow.models import ModelSignature
    from mlflow.types import ColSpec, Schema

    return ModelSignature(inputs=Schema([ColSpec("double", c) for c in PYFUNC_INPUTS]),
                          outputs=Schema([ColSpec("double", "cl"), ColSpec("double", "cd")]))


def log_pirom_model(run: MlflowRun | NullRun, rom_dir: str | os.PathLike, *, score: float | None = None,
                    score_name: str = "val_objective", register: bool = True,
                    registered_model: str | None = None) -> str | None:
    """Log ``models/<variant>/`` as a pyfunc model in ``run``, register it, and keep ``champion`` on the best.

    ``score`` (lower is better, e.g. the validation objective: never a test metric) is stored on the model version; the
    ``champion`` alias then moves to the version with the lowest score among those scored with ``score_name``.
    Returns the registered version (or None when tracking is off / not registering). The registry name is
    ``registered_model`` or else the run's ``tracking.registered_model``.
    """
    if not run.enabled:
        return None
    registered_model = registered_model or run.registered_model
    rom_dir = Path(rom_dir)
    if not rom_dir.is_dir():
        raise FileNotFoundError(f"ROM directory to log does not exist: {rom_dir}")
    if score is not None and not math.isfinite(float(score)):
        raise ValueError(f"model score '{score_name}' must be finite, got {score}")
    import mlflow

    requirements = [f"mlflow=={mlflow.__version__}", "numpy", "pandas", "torch", "aerorom"]
    # An explicit requirement list avoids MLflow's slow import-probing subprocess.
    with _fluent_uri(run.tracking_uri):
        info = _log_pyfunc_into(run, rom_dir, requirements)
        if not register:
            return None
        version = mlflow.register_model(info.model_uri, registered_model)
    tags = {"variant": rom_dir.name, "source_run": run.run_id}
    if score is not None:
        tags.update({"score_name": score_name, "score": repr(float(score))})
    for key, value in tags.items():
        run.client.set_model_version_tag(registered_model, version.version, key, value)
    if score is not None:
        promote_champion(run.client, registered_model, score_name)
    return str(version.version)


def _log_pyfunc_into(run: MlflowRun, rom_dir: Path, requirements: list[str]) -> Any:
    """``mlflow.pyfunc.log_model`` needs the fluent active run: attach to ours without ending it afterwards."""
    import mlflow

    def log() -> Any:
        example = pd.DataFrame({"alpha_deg": [5.0], "camber": [0.02], "re": [1e6]})  # the study's speed query
        return mlflow.pyfunc.log_model(name="pirom", python_model=PIROMPyfunc(), artifacts={"pirom": str(rom_dir)},
                                       signature=_pyfunc_signature(), input_example=example,
                                       pip_requirements=requirements)

    active = mlflow.active_run()
    if active is not None and active.info.run_id == run.run_id:
        return log()
    mlflow.start_run(run_id=run.run_id, nested=active is not None)
    try:
        return log()
    finally:
        # end_run marks the run FINISHED; tracked_run owns the status, so put it back to RUNNING
        mlflow.end_run()
        run.client.update_run(run.run_id, status="RUNNING")


def promote_champion(client: Any, registered_model: str = REGISTERED_MODEL, score_name: str = "val_objective") -> str | None:
    """Point the ``champion`` alias at the version with the lowest ``score`` tag; returns that version."""
    best: tuple[float, int] | None = None
    for version in client.search_model_versions(f"name='{registered_model}'"):
        tags = version.tags or {}
        if tags.get("score_name") != score_name or "score" not in tags:
            continue
        key = (float(tags["score"]), -int(version.version))  # ties go to the newest version
        if best is None or key < best:
            best = key
    if best is None:
        return None
    champion = str(-best[1])
    client.set_registered_model_alias(registered_model, CHAMPION_ALIAS, champion)
    return champion


def load_champion(tracking_uri: str, registered_model: str = REGISTERED_MODEL) -> Any:
    """The ``champion`` model as an MLflow pyfunc (predict(DataFrame[alpha_deg, camber, re]) -> cl, cd)."""
    import mlflow

    with _fluent_uri(resolve_tracking_uri(tracking_uri)):
        return mlflow.pyfunc.load_model(f"models:/{registered_model}@{CHAMPION_ALIAS}")


__all__ = [
    "TrackingConfig", "tracked_run", "MlflowRun", "NullRun", "MultirunParentCallback", "PIROMPyfunc",
    "log_pirom_model", "promote_champion", "load_champion", "flatten_config", "to_plain", "dataset_hash", "git_commit",
    "resolve_tracking_uri", "tracking_config", "ConfigError",
]
