"""Hydra callback: a multirun is one MLflow parent run, and each job's ``tracked_run`` becomes its child.

The parent's id is written to ``<sweep dir>/.mlflow_parent_run.json``, which jobs read whether they run in this
process (basic launcher) or in worker processes (joblib launcher), with no process-global state.
"""

from __future__ import annotations

import atexit
import signal
import sys
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from aerorom import io
from aerorom.workflow.tracking.config import EXPERIMENT_DESCRIPTIONS, PARENT_RUN_FILE, flatten_config, tracking_config
from aerorom.workflow.tracking.provenance import run_tags
from aerorom.workflow.tracking.runs import MlflowRun, client_for, experiment_id_for, owner_tags


class MultirunParentCallback(Callback):
    """The multirun's parent run: opened at its start, ended (FINISHED, FAILED or KILLED) at its end or exit."""

    def __init__(self) -> None:
        self._run: MlflowRun | None = None
        self._sweep_dir: Path | None = None
        self._interrupted = False
        self._previous_sigint: Any = None

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        self._watch_sigint()  # with tracking off too: a sweep's SQLite study goes through SQLAlchemy all the same
        tcfg = tracking_config(config)
        if not tcfg.enabled:
            return
        client, uri = client_for(tcfg)
        experiment_id = experiment_id_for(
            client, tcfg.sweep_experiment_name, tcfg.artifact_root, EXPERIMENT_DESCRIPTIONS["sweep_experiment_name"]
        )
        overrides = list(OmegaConf.select(config, "hydra.overrides.task", default=[]) or [])
        job_name = str(OmegaConf.select(config, "hydra.job.name", default="multirun"))
        sweeper = str(OmegaConf.select(config, "hydra.sweeper._target_", default=""))
        tags = {**run_tags(config, stage="multirun"), **owner_tags()}
        tags.update(sweep_overrides=" ".join(overrides)[:5000], sweeper=sweeper)
        kind = "optuna sweep" if "optuna" in sweeper.lower() else "multirun"
        created = client.create_run(experiment_id, run_name=f"{kind} · {job_name} · {tags['experiment']}", tags=tags)
        self._run = MlflowRun(client, created.info.run_id, experiment_id, uri)
        params = OmegaConf.select(config, "hydra.sweeper.params", default=None)
        if params:
            self._run.log_params({f"search.{k}": v for k, v in flatten_config(params).items()})
        self._sweep_dir = Path(str(config.hydra.sweep.dir)).resolve()
        io.write_json(
            self._sweep_dir / PARENT_RUN_FILE, {"run_id": self._run.run_id, "experiment_id": experiment_id, "uri": uri}
        )
        # a failing job or Ctrl-C skips on_multirun_end: the parent must not stay RUNNING forever
        atexit.register(self._end_unfinished)

    def _watch_sigint(self) -> None:
        """Remember a Ctrl-C, then let it act as before (KeyboardInterrupt). Code between the job and this
        callback can turn the interrupt into another exception (a trial store refusing the interrupted trial) or
        swallow it, and the parent must still end KILLED."""
        previous = signal.getsignal(signal.SIGINT)

        def on_sigint(signum: int, frame: Any) -> None:
            self._interrupted = True
            if callable(previous):
                previous(signum, frame)
            else:
                raise KeyboardInterrupt

        try:
            signal.signal(signal.SIGINT, on_sigint)
        except ValueError:  # not the main thread: no handler can be set; the exception in flight decides
            return
        self._previous_sigint = previous

    def on_job_start(self, config: DictConfig, **kwargs: Any) -> None:
        # Python drops an exception raised inside a finaliser ("Exception ignored in ..."): a Ctrl-C that landed in
        # SQLAlchemy's weakref callback left the sweep running all its trials (CI). The next job does not start.
        if self._interrupted:
            raise KeyboardInterrupt

    def _restore_sigint(self) -> None:
        if self._previous_sigint is not None:
            try:
                signal.signal(signal.SIGINT, self._previous_sigint)
            except ValueError:
                pass
            self._previous_sigint = None

    def _end_unfinished(self) -> None:
        if self._run is not None:
            self._run.client.set_terminated(self._run.run_id, "KILLED" if self._interrupted else "FAILED")
            self._run = None

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        self._restore_sigint()
        if self._run is None:
            return
        # Hydra calls this from a `finally`: an exception in flight means a failed job or Ctrl-C
        in_flight = sys.exc_info()[1]
        if self._interrupted or isinstance(in_flight, KeyboardInterrupt):
            status = "KILLED"
        else:
            status = "FINISHED" if in_flight is None else "FAILED"
        try:
            if self._sweep_dir is not None:
                for name in ("optimization_results.yaml", "multirun.yaml"):
                    if (self._sweep_dir / name).is_file():
                        self._run.log_artifact(self._sweep_dir / name, "sweep")
                self._log_best_child(self._run, self._sweep_dir / "optimization_results.yaml")
        finally:
            self._run.client.set_terminated(self._run.run_id, status)
            self._run = None
            atexit.unregister(self._end_unfinished)

    @staticmethod
    def _log_best_child(run: MlflowRun, results_file: Path) -> None:
        """Copy the sweep's objective (from optimization_results.yaml) onto the parent for one-glance comparison."""
        results = OmegaConf.load(results_file) if results_file.is_file() else None
        if not isinstance(results, DictConfig):
            return
        best = results.get("best_value")
        if isinstance(best, (int, float)) and not isinstance(best, bool):
            run.log_metrics({"best_objective": float(best)})
        if results.get("best_params"):
            run.set_tags({f"best.{k}": v for k, v in flatten_config(results.best_params).items()})
