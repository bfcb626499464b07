"""hparams_search=rom_optuna through the real hydra-optuna-sweeper and a real SQLite Optuna storage.

The sweep runs tests/workflow_tracking_app.py (a real Hydra app with the ROM group's searchable keys), so the
search space, storage, seeding and stop/resume behaviour are checked independently of training cost.
"""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pytest
from mlflow.tracking import MlflowClient

from aerorom.apps import conf_dir

APP = Path(__file__).resolve().parents[1] / "helpers" / "tracking_app" / "app.py"


def sweep_args(root: Path, n_trials: int, *extra: str) -> list[str]:
    return [
        sys.executable,
        str(APP),
        "-m",
        f"hydra.searchpath=[file://{conf_dir()}]",
        f"paths.root={root}",
        "hparams_search=rom_optuna",
        f"hydra.sweeper.n_trials={n_trials}",
        f"hydra.sweep.dir={root}/multirun/${{now:%H-%M-%S-%f}}",
        *extra,
    ]


def run_sweep(root: Path, n_trials: int, *extra: str) -> None:
    done = subprocess.run(
        sweep_args(root, n_trials, *extra), cwd=root, capture_output=True, text=True, timeout=300, env=_env()
    )
    assert done.returncode == 0, done.stderr[-3000:]


def _env() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if k not in ("MLFLOW_TRACKING_URI", "OPTUNA_STORAGE")}


def study_at(root: Path) -> optuna.Study:
    return optuna.load_study(study_name="rom_toy", storage=f"sqlite:///{root}/optuna.db")


def completed(study: optuna.Study) -> list[optuna.trial.FrozenTrial]:
    return [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]


def _completed_trials_readonly(db: Path) -> int:
    """Poll the sweep's storage without creating its schema (optuna.load_study would race the sweeper to it)."""
    if not db.exists():
        return 0
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as con:
            return con.execute("SELECT count(*) FROM trials WHERE state = 'COMPLETE'").fetchone()[0]
    except sqlite3.OperationalError:  # schema not created yet, or the database is locked for a moment
        return 0


def test_stopped_sweep_resumes_and_trials_accumulate(tmp_path):
    # a long sweep, interrupted (Ctrl-C) once two trials are stored
    proc = subprocess.Popen(
        sweep_args(tmp_path, 40, "toy.sleep_s=0.4"),
        cwd=tmp_path,
        env=_env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline:
            if _completed_trials_readonly(tmp_path / "optuna.db") >= 2:
                break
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
    assert searched == {
        "model.width",
        "model.depth",
        "model.activation",
        "model.lr",
        "model.weight_decay",
        "model.epochs",
        "model.batch_size",
    }
    # each sweep invocation is one MLflow parent run holding its trials as children
    client = MlflowClient(tracking_uri=f"sqlite:///{tmp_path}/mlflow.db")
    exp = client.get_experiment_by_name("toy")  # the toy app keeps its sweeps in its own experiment
    runs = client.search_runs([exp.experiment_id])
    parents = [r for r in runs if r.data.tags["stage"] == "multirun"]
    assert len(parents) == 2
    assert sorted(p.info.status for p in parents) == ["FINISHED", "KILLED"]  # the interrupted one is closed too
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


def test_rom_optuna_sweeps_the_real_train_app_and_resumes(tmp_path):
    """`aerorom-train -m hparams_search=rom_optuna` on the committed dataset (epochs pinned small), then resumed."""
    import shutil

    repo = Path(__file__).resolve().parents[2]
    shutil.copytree(repo / "data" / "processed" / "paper", tmp_path / "data" / "processed" / "paper")
    train = Path(sys.executable).parent / "aerorom-train"
    # a fixed override removes the key from the search space: keeps each trial to a few seconds
    args = [
        str(train),
        "-m",
        "hparams_search=rom_optuna",
        f"paths.root={tmp_path}",
        "model.epochs=20",
        "model.batch_size=0",
        f"hydra.sweep.dir={tmp_path}/multirun/${{now:%H-%M-%S-%f}}",
    ]
    env = {**_env(), "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1"}
    for n_trials in (2, 1):
        done = subprocess.run(
            args + [f"hydra.sweeper.n_trials={n_trials}"],
            cwd=tmp_path,
            env=env,
            capture_output=True,
            text=True,
            timeout=400,
        )
        assert done.returncode == 0, done.stderr[-3000:]
    study = optuna.load_study(study_name="rom_iteration2", storage=f"sqlite:///{tmp_path}/optuna.db")
    trials = completed(study)
    assert len(trials) == 3
    assert {"model.width", "model.depth", "model.activation", "model.lr", "model.weight_decay"} <= set(trials[0].params)
    assert "model.epochs" not in trials[0].params
    # the trials' objective is the validation objective each train run logged, and nothing touched <root>/models
    uri = f"sqlite:///{tmp_path}/mlflow.db"
    client = MlflowClient(tracking_uri=uri, registry_uri=uri)
    exp = client.get_experiment_by_name("aerorom-sweeps")
    children = [r for r in client.search_runs([exp.experiment_id]) if r.data.tags["stage"] == "train"]
    assert sorted(r.data.metrics["val_objective"] for r in children) == pytest.approx(sorted(t.value for t in trials))
    assert all(r.data.tags["experiment"] == "rom_optuna" for r in children)
    assert not (tmp_path / "models").exists()
    # a sweep's trials are not deployments: no model version, so `champion` cannot move to a trial's model
    assert client.search_model_versions("name='aerorom-pirom-paper'") == []


def test_resuming_continues_the_search_instead_of_replaying_it(tmp_path):
    run_sweep(tmp_path, 3)
    first = [t.params for t in study_at(tmp_path).trials]
    run_sweep(tmp_path, 3)  # the same command again
    trials = study_at(tmp_path).trials
    assert len(trials) == 6 and [t.params for t in trials[:3]] == first
    assert all(t.params not in first for t in trials[3:])  # new points, not the start again
    # still deterministic: the same study state continues the same way
    other = tmp_path / "again"
    other.mkdir()
    run_sweep(other, 3)
    run_sweep(other, 3)
    assert [t.params for t in study_at(other).trials] == [t.params for t in trials]


def test_trials_left_running_by_an_interrupted_sweep_are_closed_at_the_next_start(tmp_path):
    proc = subprocess.Popen(
        sweep_args(tmp_path, 40, "toy.sleep_s=2.0"),
        cwd=tmp_path,
        env=_env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline and _completed_trials_readonly(tmp_path / "optuna.db") < 1:
            time.sleep(0.3)
        time.sleep(0.5)  # inside the next trial
    finally:
        proc.kill()  # no chance to clean up: its running trial stays RUNNING
        proc.wait(timeout=60)
    states = [t.state for t in study_at(tmp_path).trials]
    assert optuna.trial.TrialState.RUNNING in states
    run_sweep(tmp_path, 1)
    assert optuna.trial.TrialState.RUNNING not in [t.state for t in study_at(tmp_path).trials]


def test_a_changed_search_space_on_resume_is_refused_clearly(tmp_path):
    run_sweep(tmp_path, 2)
    done = subprocess.run(
        sweep_args(tmp_path, 2, "model.width=choice(8,12)"),
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        env=_env(),
    )
    assert done.returncode != 0
    assert "searched model.width over" in done.stderr and "hydra.sweeper.study_name" in done.stderr
    assert optuna.trial.TrialState.RUNNING not in [t.state for t in study_at(tmp_path).trials]


def test_two_workers_closing_the_same_orphan_at_once_do_not_crash(tmp_path, monkeypatch):
    # the race CI met on Postgres: both workers saw the orphan RUNNING, one closed it first
    import socket

    from aerorom.workflow.sweeps import HOST_ATTR, PID_ATTR, fail_orphaned_trials

    storage = f"sqlite:///{tmp_path / 'race.db'}"
    mine = optuna.create_study(study_name="race", storage=storage)
    trial = mine.ask()
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait(timeout=60)
    mine._storage.set_trial_system_attr(trial._trial_id, HOST_ATTR, socket.gethostname())
    mine._storage.set_trial_system_attr(trial._trial_id, PID_ATTR, str(dead.pid))

    seen = mine.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,))  # my view, before the other
    assert fail_orphaned_trials(optuna.load_study(study_name="race", storage=storage)) == [trial.number]
    monkeypatch.setattr(mine, "get_trials", lambda **_: seen)
    assert fail_orphaned_trials(mine) == []  # already closed by the other worker: skipped, not raised
    assert optuna.load_study(study_name="race", storage=storage).trials[0].state == optuna.trial.TrialState.FAIL
