"""hparams_search=rom_optuna through the real hydra-optuna-sweeper and a real SQLite Optuna storage.

The sweep runs tests/workflow_tracking_app.py (a real Hydra app with the ROM group's searchable keys), so the
search space, storage, seeding and stop/resume behaviour are checked independently of training cost.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pytest
from mlflow.tracking import MlflowClient

from aerorom.apps import conf_dir

APP = Path(__file__).resolve().parent / "workflow_tracking_app.py"


def sweep_args(root: Path, n_trials: int, *extra: str) -> list[str]:
    return [sys.executable, str(APP), "-m", f"hydra.searchpath=[file://{conf_dir()}]", f"paths.root={root}",
            "hparams_search=rom_optuna", f"hydra.sweeper.n_trials={n_trials}",
            f"hydra.sweep.dir={root}/multirun/${{now:%H-%M-%S-%f}}", *extra]


def run_sweep(root: Path, n_trials: int, *extra: str) -> None:
    done = subprocess.run(sweep_args(root, n_trials, *extra), cwd=root, capture_output=True, text=True,
                          timeout=300, env=_env())
    assert done.returncode == 0, done.stderr[-3000:]


def _env() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if k not in ("MLFLOW_TRACKING_URI", "OPTUNA_STORAGE")}


def study_at(root: Path) -> optuna.Study:
    return optuna.load_study(study_name="rom_toy", storage=f"sqlite:///{root}/optuna.db")


def completed(study: optuna.Study) -> list[optuna.trial.FrozenTrial]:
    return [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]


def test_stopped_sweep_resumes_and_trials_accumulate(tmp_path):
    # a long sweep, interrupted (Ctrl-C) once two trials are stored
    proc = subprocess.Popen(sweep_args(tmp_path, 40, "toy.sleep_s=0.4"), cwd=tmp_path, env=_env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline:
            if (tmp_path / "optuna.db").exists():
                try:
                    if len(completed(study_at(tmp_path))) >= 2:
                        break
                except KeyError:  # study not created yet
                    pass
            time.sleep(0.3)
        else:
            raise AssertionError("the sweep stored no two trials within 120 s")
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=60)
    before = completed(study_at(tmp_path))
    assert 2 <= len(before) < 40

    run_sweep(tmp_path, 3)
    after = completed(study_at(tmp_path))
    assert len(after) == len(before) + 3
    assert {t.number for t in before} <= {t.number for t in after}  # nothing lost
    searched = set(after[-1].params)
    assert searched == {"model.width", "model.depth", "model.activation", "model.lr", "model.weight_decay",
                        "model.epochs", "model.batch_size"}
    # each sweep invocation is one MLflow parent run holding its trials as children
    client = MlflowClient(tracking_uri=f"sqlite:///{tmp_path}/mlflow.db")
    exp = client.get_experiment_by_name("rom_optuna")
    runs = client.search_runs([exp.experiment_id])
    parents = [r for r in runs if r.data.tags["stage"] == "multirun"]
    assert len(parents) == 2
    resumed = max(parents, key=lambda r: r.info.start_time)
    kids = [r for r in runs if r.data.tags.get("mlflow.parentRunId") == resumed.info.run_id]
    assert len(kids) == 3
    assert resumed.data.metrics["best_objective"] == pytest.approx(min(t.value for t in after))  # whole study


def test_seeded_sampler_proposes_the_same_trials(tmp_path):
    first, second = tmp_path / "a", tmp_path / "b"
    for root in (first, second):
        root.mkdir()
        run_sweep(root, 3, "seed=7")
    assert [t.params for t in study_at(first).trials] == [t.params for t in study_at(second).trials]
