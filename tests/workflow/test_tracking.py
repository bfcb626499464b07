"""aerorom.tracking against a real MLflow SQLite store, through a real Hydra app (tests/workflow_tracking_app.py).

Single runs, multiruns with the basic launcher (jobs in this process) and the joblib launcher (jobs in worker
processes), tracking=none, and the error messages for bad input.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from mlflow.tracking import MlflowClient
from omegaconf import OmegaConf

from aerorom.apps import conf_dir
from aerorom.config import ConfigError
from aerorom.workflow.tracking.config import flatten_config, resolve_tracking_uri
from aerorom.workflow.tracking.provenance import dataset_hash
from aerorom.workflow.tracking.runs import NullRun, tracked_run

APP = Path(__file__).resolve().parents[1] / "helpers" / "tracking_app" / "app.py"
APP_CONF = Path(__file__).resolve().parents[1] / "helpers" / "tracking_app"
LR_TERM = (math.log10(0.003) + 2.5) ** 2  # the toy objective's learning-rate term at the default model.lr


@pytest.fixture(autouse=True)
def _own_store_only(monkeypatch):
    """A user's MLFLOW_TRACKING_URI would redirect these runs away from the test's temporary store."""
    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)
    monkeypatch.delenv("MLFLOW_REGISTRY_URI", raising=False)


def run_app(root: Path, *overrides: str, multirun: bool = False) -> subprocess.CompletedProcess:
    """Run the toy Hydra app as a user would, with the project's conf/ on Hydra's search path."""
    env = {k: v for k, v in os.environ.items() if k != "MLFLOW_TRACKING_URI"}
    args = (
        [sys.executable, str(APP)]
        + (["-m"] if multirun else [])
        + [
            f"hydra.searchpath=[file://{conf_dir()}]",
            f"paths.root={root}",
            f"hydra.run.dir={root}/outputs/run",
            f"hydra.sweep.dir={root}/multirun",
            *overrides,
        ]
    )
    done = subprocess.run(args, cwd=root, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    return done


def client_for(root: Path) -> MlflowClient:
    return MlflowClient(tracking_uri=f"sqlite:///{root}/mlflow.db")


def runs_of(client: MlflowClient, experiment: str):
    exp = client.get_experiment_by_name(experiment)
    assert exp is not None, f"experiment {experiment} was not created"
    return client.search_runs([exp.experiment_id])


def test_single_run_logs_params_metrics_tags_and_artifacts(tmp_path):
    run_app(tmp_path, "toy.x=3", "toy.y=1")
    client = client_for(tmp_path)
    (run,) = runs_of(client, "toy")
    assert run.info.status == "FINISHED"
    assert run.data.metrics["objective"] == pytest.approx((3 - 1) ** 2 + (1 + 2) ** 2 + LR_TERM)
    assert run.data.params["toy.x"] == "3"
    assert run.data.params["paths.root"] == str(tmp_path)  # resolved, not the ${...} text
    tags = run.data.tags
    assert tags["experiment"] == "toy" and tags["iteration"] == "0" and tags["stage"] == "toy"
    assert len(tags["git_commit"].removesuffix("+dirty")) == 40 or tags["git_commit"] == "unknown"
    assert "mlflow.parentRunId" not in tags
    names = {a.path for a in client.list_artifacts(run.info.run_id)}
    assert {"config", "figures", "metrics"} <= names
    # artifacts live under <root>/mlartifacts, never in the cwd's ./mlruns
    assert (tmp_path / "mlartifacts" / "toy").is_dir()


def test_basic_launcher_multirun_is_one_parent_with_a_child_per_job(tmp_path):
    run_app(tmp_path, "toy.x=0,2", multirun=True)
    client = client_for(tmp_path)
    runs = runs_of(client, "toy")
    parents = [r for r in runs if r.data.tags.get("stage") == "multirun"]
    children = [r for r in runs if r.data.tags.get("stage") == "toy"]
    assert len(parents) == 1 and len(children) == 2
    assert {c.data.tags["mlflow.parentRunId"] for c in children} == {parents[0].info.run_id}
    assert sorted(c.data.metrics["x"] for c in children) == [0.0, 2.0]
    assert parents[0].info.status == "FINISHED"
    assert "toy.x=0,2" in parents[0].data.tags["sweep_overrides"]


def test_a_failing_job_marks_its_run_and_the_parent_failed(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "MLFLOW_TRACKING_URI"}
    done = subprocess.run(
        [
            sys.executable,
            str(APP),
            "-m",
            f"hydra.searchpath=[file://{conf_dir()}]",
            f"paths.root={tmp_path}",
            f"hydra.sweep.dir={tmp_path}/multirun",
            "toy.x=0,1",
            "toy.fail_at_x=1",
        ],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode != 0 and "toy job asked to fail at x=1" in done.stderr
    runs = runs_of(client_for(tmp_path), "toy")
    status = {r.data.tags["stage"] + (r.data.params.get("toy.x") or ""): r.info.status for r in runs}
    assert status == {"multirun": "FAILED", "toy0": "FINISHED", "toy1": "FAILED"}


def test_joblib_launcher_children_in_worker_processes_find_their_parent(tmp_path):
    run_app(tmp_path, "toy.x=1,5", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2", multirun=True)
    client = client_for(tmp_path)
    runs = runs_of(client, "toy")
    (parent,) = [r for r in runs if r.data.tags.get("stage") == "multirun"]
    children = [r for r in runs if r.data.tags.get("stage") == "toy"]
    assert len(children) == 2
    assert all(c.data.tags["mlflow.parentRunId"] == parent.info.run_id for c in children)
    assert sorted(c.data.metrics["objective"] for c in children) == pytest.approx([4.0 + LR_TERM, 20.0 + LR_TERM])


def test_tracking_none_logs_nothing_but_the_app_still_runs(tmp_path):
    run_app(tmp_path, "tracking=none", "toy.x=1")
    assert not (tmp_path / "mlflow.db").exists()
    assert json.loads(next((tmp_path / "metrics" / "toy").glob("*.json")).read_text())["objective"] == pytest.approx(
        4.0 + LR_TERM
    )


def _compose(root: Path, *overrides: str):
    with initialize_config_dir(config_dir=str(APP_CONF)):
        return compose("app", overrides=[f"hydra.searchpath=[file://{conf_dir()}]", f"paths.root={root}", *overrides])


def test_tracked_run_marks_a_failed_block_failed_and_reraises(tmp_path):
    cfg = _compose(tmp_path)
    with pytest.raises(RuntimeError, match="boom"):
        with tracked_run(cfg, stage="toy") as run:
            run.log_metrics({"partial": 1.0})
            raise RuntimeError("boom")
    (failed,) = runs_of(client_for(tmp_path), "toy")
    assert failed.info.status == "FAILED" and failed.data.metrics["partial"] == 1.0


def test_non_numeric_metric_is_rejected_naming_the_key(tmp_path):
    cfg = _compose(tmp_path)
    with tracked_run(cfg, stage="toy") as run:
        with pytest.raises(TypeError, match="metric 'lap_time_s' must be a number"):
            run.log_metrics({"lap_time_s": "fast"})
    with pytest.raises(TypeError, match="metric 'v_max_kmh'"):
        NullRun().log_metrics({"v_max_kmh": None})


def test_bad_tracking_value_fails_naming_the_key(tmp_path):
    cfg = _compose(tmp_path, "tracking.uri=' '")
    with pytest.raises(ConfigError, match="tracking.uri"):
        with tracked_run(cfg, stage="toy"):
            pass
    cfg = _compose(tmp_path, "+tracking.colour=red")
    with pytest.raises(ConfigError, match="colour"):
        with tracked_run(cfg, stage="toy"):
            pass


def test_long_param_values_are_cut_to_mlflow_limit(tmp_path):
    cfg = _compose(tmp_path, f"+toy.note={'n' * 7000}")
    with tracked_run(cfg, stage="toy") as run:
        pass
    params = client_for(tmp_path).get_run(run.run_id).data.params
    assert 5000 < len(params["toy.note"]) <= 6000 and params["toy.note"].endswith("...")


def test_env_uri_overrides_config_and_relative_sqlite_is_made_absolute(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert resolve_tracking_uri("sqlite:///rel/m.db") == f"sqlite:///{tmp_path}/rel/m.db"
    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{tmp_path}/other.db")
    assert resolve_tracking_uri("sqlite:///ignored.db") == f"sqlite:///{tmp_path}/other.db"


def test_dataset_hash_changes_with_content_and_flatten_keeps_lists_whole(tmp_path):
    assert dataset_hash(tmp_path / "missing") == "none"
    (tmp_path / "train.csv").write_text("a,b\n1,2\n")
    first = dataset_hash(tmp_path)
    (tmp_path / "train.csv").write_text("a,b\n1,3\n")
    assert dataset_hash(tmp_path) != first and len(first) == 16
    flat = flatten_config(OmegaConf.create({"a": {"b": 1, "c": [1, 2]}, "d": "${a.b}"}))
    assert flat == {"a.b": 1, "a.c": "[1, 2]", "d": 1}


def _start_sleeping_run(root: Path) -> subprocess.Popen:
    """The toy app in its own process, inside its tracked run for a while (so it can be killed there)."""
    env = {k: v for k, v in os.environ.items() if k != "MLFLOW_TRACKING_URI"}
    args = [
        sys.executable,
        str(APP),
        f"hydra.searchpath=[file://{conf_dir()}]",
        f"paths.root={root}",
        f"hydra.run.dir={root}/outputs/sleep",
        "toy.sleep_s=0",
        "+toy.hold_s=60",
    ]
    return subprocess.Popen(args, cwd=root, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def _wait_for_running(client: MlflowClient, timeout_s: float = 90.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        exp = client.get_experiment_by_name("toy")
        if exp is not None:
            running = client.search_runs([exp.experiment_id], filter_string="attributes.status = 'RUNNING'")
            if running:
                return running[0]
        time.sleep(0.5)
    raise AssertionError("the toy run never reached RUNNING")


def test_sigterm_ends_the_run_killed(tmp_path):
    proc = _start_sleeping_run(tmp_path)
    run = _wait_for_running(client_for(tmp_path))
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 143
    assert client_for(tmp_path).get_run(run.info.run_id).info.status == "KILLED"


def test_a_run_left_running_by_kill_9_is_closed_by_the_next_start(tmp_path):
    proc = _start_sleeping_run(tmp_path)
    run = _wait_for_running(client_for(tmp_path))
    proc.kill()
    proc.wait(timeout=60)
    assert client_for(tmp_path).get_run(run.info.run_id).info.status == "RUNNING"  # what SIGKILL leaves
    run_app(tmp_path)  # the next start of any stage in this experiment
    orphan = client_for(tmp_path).get_run(run.info.run_id)
    assert orphan.info.status == "KILLED"
    assert "had ended" in orphan.data.tags["mlflow.note.content"]
    assert all(
        r.info.status == "FINISHED" for r in runs_of(client_for(tmp_path), "toy") if r.info.run_id != run.info.run_id
    )


def test_stage_runs_follow_the_naming_scheme_with_readable_names_and_described_experiments(tmp_path, make_cfg):
    cfg = make_cfg("tracking=mlflow", "experiment=iteration3", "track=circuit", "track.name=Montreal")
    with tracked_run(cfg, stage="simulate"):
        pass
    client = client_for(tmp_path)
    (run,) = runs_of(client, "aerorom")
    assert run.info.run_name == "simulate · iteration3 · Montreal"
    assert run.data.tags["track"] == "Montreal" and run.data.tags["controller"] == "objective"
    assert run.data.tags["iteration"] == "3" and run.data.tags["model_variant"] == "iteration2"
    assert "stage run" in client.get_experiment_by_name("aerorom").tags["mlflow.note.content"]
    assert "logs nothing here" in client.get_experiment_by_name("Default").tags["mlflow.note.content"]
