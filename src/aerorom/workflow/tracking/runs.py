"""MLflow tracking for every stage: one run per app invocation, one parent run per Hydra multirun.

Apps wrap their work in ``with tracked_run(cfg, stage="train") as run:``. The run logs the flattened, resolved
config as params, the tags users filter on in the MLflow UI (experiment, iteration, stage, git commit, dataset
hash) and the resolved config as an artifact. Inside a Hydra multirun the run becomes a child of the sweep's
parent run (:class:`.multirun.MultirunParentCallback`).

``tracking=none`` gives a :class:`NullRun`: the same methods, logging nothing, so apps need no branches.
"""

from __future__ import annotations

import os
import signal
import socket
import threading
import time
import warnings
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from numbers import Real
from pathlib import Path
from typing import Any

from omegaconf import DictConfig

from aerorom import io
from aerorom.workflow.tracking.config import (
    EXPERIMENT_DESCRIPTIONS,
    MLFLOW_DEFAULT_EXPERIMENT,
    REGISTERED_MODEL,
    TrackingConfig,
    flatten_config,
    resolve_tracking_uri,
    to_plain,
    tracking_config,
)
from aerorom.workflow.tracking.provenance import job_label, parent_run_of_job, readable_run_name, run_tags
from aerorom.workflow.tracking.store import disk_full_named, open_client


class NullRun:
    """What ``tracking=none`` returns: every logging call is accepted and dropped (a user option, not a mock)."""

    def log_metrics(self, metrics: Mapping[str, Any], step: int | None = None) -> None:
        _check_metrics(metrics)  # a bad value fails with tracking off too

    def _drop(self, *args: Any, **kwargs: Any) -> None:
        pass

    log_params = log_artifact = log_dict = log_figure = set_tags = log_dataset = _drop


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


@dataclass
class MlflowRun:
    """One MLflow run, driven through an explicit ``MlflowClient`` (no fluent global state to leak between jobs)."""

    client: Any
    run_id: str
    experiment_id: str
    tracking_uri: str
    registered_model: str = REGISTERED_MODEL  # the registry name log_pirom_model uses (tracking.registered_model)
    register_policy: str = "auto"  # tracking.register: auto | always | never

    def log_params(self, params: Mapping[str, Any]) -> None:
        from mlflow.entities import Param
        from mlflow.utils.validation import MAX_ENTITY_KEY_LENGTH, MAX_PARAM_VAL_LENGTH

        items = [
            Param(str(k)[:MAX_ENTITY_KEY_LENGTH], _shortened(str(v), MAX_PARAM_VAL_LENGTH)) for k, v in params.items()
        ]
        for chunk in _chunks(items, 100):  # MLflow takes at most 100 params, 100 tags, 1000 metrics a request
            self.client.log_batch(self.run_id, params=chunk)

    def log_metrics(self, metrics: Mapping[str, Any], step: int | None = None) -> None:
        from mlflow.entities import Metric

        stamp = int(time.time() * 1000)
        for chunk in _chunks([Metric(k, v, stamp, step or 0) for k, v in _check_metrics(metrics).items()], 1000):
            self.client.log_batch(self.run_id, metrics=chunk)

    def log_artifact(self, path: str | os.PathLike, artifact_path: str | None = None) -> None:
        """A file, or a folder with everything in it, under ``artifact_path``."""
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"artifact to log does not exist: {path}")
        if path.is_dir():
            self.client.log_artifacts(self.run_id, str(path), artifact_path)
        else:
            self.client.log_artifact(self.run_id, str(path), artifact_path)

    def log_dict(self, obj: Any, artifact_file: str) -> None:
        self.client.log_dict(self.run_id, obj, artifact_file)

    def log_figure(self, figure: Any, artifact_file: str) -> None:
        self.client.log_figure(self.run_id, figure, artifact_file)

    def log_dataset(self, frame: Any, name: str, source: str | os.PathLike, context: str) -> None:
        """Record a table as one of the run's inputs (the UI's Dataset column): its name, source file, digest and
        schema, with ``context`` (``training``, ``validation``, ``evaluation``)."""
        from mlflow.data.pandas_dataset import from_pandas
        from mlflow.entities import DatasetInput, InputTag

        with warnings.catch_warnings():
            # MLflow registers its local-artifact source class twice and warns that a path matches "both"; they
            # are the same class, so the choice is not ambiguous
            warnings.filterwarnings("ignore", message="The specified dataset source can be interpreted")
            dataset = from_pandas(frame, source=str(Path(source).resolve()), name=name)
        entity = DatasetInput(dataset._to_mlflow_entity(), tags=[InputTag("mlflow.data.context", context)])
        self.client.log_inputs(self.run_id, datasets=[entity])

    def set_tags(self, tags: Mapping[str, Any]) -> None:
        from mlflow.entities import RunTag

        for chunk in _chunks([RunTag(str(k), str(v)) for k, v in tags.items()], 100):
            self.client.log_batch(self.run_id, tags=chunk)


def _chunks(items: list, size: int) -> list[list]:
    return [items[start : start + size] for start in range(0, len(items), size)]


def _shortened(text: str, limit: int) -> str:
    """text cut to MLflow's length limit, marked with "..." where it was cut."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def client_for(tcfg: TrackingConfig) -> tuple[Any, str]:
    """A client on the configured store (checked, its schema created under a lock: :func:`.store.open_client`)."""
    uri = resolve_tracking_uri(tcfg.uri)
    return open_client(uri), uri


def experiment_id_for(client: Any, name: str, artifact_root: str, description: str | None = None) -> str:
    """Get or create the MLflow experiment; artifacts go under ``artifact_root`` (not the cwd's ./mlruns).

    A new experiment gets ``description`` (the UI shows it above the runs); MLflow's own ``Default`` experiment
    is described as unused at the same time, so nobody looks for runs there.
    """
    found = client.get_experiment_by_name(name)
    if found is not None:
        return found.experiment_id
    # a local store keeps artifacts under artifact_root; a tracking server decides itself (a local path here would
    # leave each worker's artifacts on its own disk)
    remote = client.tracking_uri.startswith(("http://", "https://"))
    location = None if remote else (Path(artifact_root).resolve() / name).as_uri()
    tags = {"mlflow.note.content": description} if description else None
    default = client.get_experiment_by_name(MLFLOW_DEFAULT_EXPERIMENT)
    if default is not None and "mlflow.note.content" not in (default.tags or {}):
        client.set_experiment_tag(
            default.experiment_id,
            "mlflow.note.content",
            "MLflow's built-in experiment: aerorom logs nothing here (see 'study', 'aerorom' and 'aerorom-sweeps').",
        )
    try:
        return client.create_experiment(name, artifact_location=location, tags=tags)
    except Exception:
        # another worker process created it between our look-up and create
        found = client.get_experiment_by_name(name)
        if found is None:
            raise
        return found.experiment_id


@contextmanager
def tracked_run(cfg: DictConfig, stage: str) -> Iterator[MlflowRun | NullRun]:
    """Open an MLflow run for one stage invocation (child of the multirun parent inside a Hydra multirun).

    The run ends FINISHED when the block completes, KILLED when the process is interrupted (Ctrl-C, or SIGTERM as
    ``dvc repro`` and schedulers send it) and FAILED (re-raising) when it raises. Runs of this machine left RUNNING
    by a process that no longer exists (``kill -9``, a power cut) are closed as KILLED when the next run starts.
    """
    tcfg = tracking_config(cfg)
    if not tcfg.enabled:
        yield NullRun()
        return
    parent = parent_run_of_job()
    client, uri = client_for(tcfg)
    with disk_full_named(uri, tcfg.artifact_root):
        if parent is not None and parent.get("uri") == uri:
            experiment_id = parent["experiment_id"]  # children sit with their parent so the UI nests them
        else:
            parent = None
            experiment_id = experiment_id_for(
                client, tcfg.experiment_name, tcfg.artifact_root, EXPERIMENT_DESCRIPTIONS["experiment_name"]
            )
        close_orphaned_runs(client, experiment_id)
        tags = {**run_tags(cfg, stage), **owner_tags()}
        if parent is not None:
            tags["mlflow.parentRunId"] = parent["run_id"]
        if label := job_label():
            tags["overrides"] = label[:5000]  # the job's override string (a multirun's job) as a tag, not the name
        created = client.create_run(experiment_id, run_name=readable_run_name(tags)[:250], tags=tags)
        run = MlflowRun(client, created.info.run_id, experiment_id, uri, tcfg.registered_model, tcfg.register)
        try:
            with terminate_as_exit():
                run.log_params(flatten_config(cfg))
                run.log_dict(to_plain(cfg), "config/resolved_config.yaml")
                yield run
        except (KeyboardInterrupt, SystemExit):
            _end_failed(client, run.run_id, "KILLED")
            raise
        except BaseException:
            _end_failed(client, run.run_id, "FAILED")
            raise
        client.set_terminated(run.run_id, "FINISHED")


def _end_failed(client: Any, run_id: str, status: str) -> None:
    """End a run whose block failed; if the store itself fails now (a full disk), the block's error is the one to
    report: the run stays RUNNING and the next start closes it as KILLED (:func:`close_orphaned_runs`)."""
    try:
        client.set_terminated(run_id, status)
    except Exception:
        pass


#: Which process owns a RUNNING run, so a later start can tell an orphan (its process is gone) from a live run.
OWNER_HOST_TAG = "aerorom.host"
OWNER_PID_TAG = "aerorom.pid"


def owner_tags() -> dict[str, str]:
    return {OWNER_HOST_TAG: socket.gethostname(), OWNER_PID_TAG: str(os.getpid())}


@contextmanager
def terminate_as_exit() -> Iterator[None]:
    """Inside the block, SIGTERM raises ``SystemExit(143)`` so ``finally`` blocks and run bookkeeping still run.

    Only the main thread can install signal handlers; elsewhere (a worker thread) the block runs unchanged.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: Any) -> None:
        raise SystemExit(128 + signum)

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def close_orphaned_runs(client: Any, experiment_id: str) -> None:
    """End as KILLED (with a note) every RUNNING run of ``experiment_id`` whose owning process on this host is gone.

    Runs of other hosts are left alone: from here nobody can tell whether they still run.
    """
    host = socket.gethostname()
    for found in client.search_runs([experiment_id], filter_string="attributes.status = 'RUNNING'", max_results=500):
        tags = found.data.tags
        if tags.get(OWNER_HOST_TAG) != host or not tags.get(OWNER_PID_TAG, "").isdigit():
            continue
        pid = int(tags[OWNER_PID_TAG])
        if pid == os.getpid() or io.pid_alive(pid):  # ours (e.g. this multirun's parent) or still running
            continue
        note = f"closed as KILLED by a later run: its process {pid} on {host} had ended"
        client.set_tag(found.info.run_id, "mlflow.note.content", note)
        client.set_terminated(found.info.run_id, "KILLED")
