"""Scaling out: one Optuna study shared by two sweep workers on a real PostgreSQL, MLflow as a team server, and
the cluster launcher (hydra-submitit-launcher) in its local mode.

The services are real and throwaway (tests/helpers/services.py, scripts/test_services.sh): PostgreSQL on a Unix
socket in a temporary directory, ``mlflow server`` on 127.0.0.1 with that PostgreSQL as its backend store and its
own artifact store. The sweeps run the toy Hydra app (tests/helpers/tracking_app) with ``hparams_search=rom_optuna``,
as tests/workflow/test_optuna.py does on SQLite, so trial bookkeeping is checked independently of training cost.
The fixtures are in tests/workflow/conftest.py; the interrupted two-worker sweep: tests/workflow/test_robustness.py.
"""

from __future__ import annotations

from pathlib import Path

import optuna
import pytest
from mlflow.tracking import MlflowClient
from omegaconf import OmegaConf

from aerorom.apps import conf_dir
from tests.helpers.processes import cli, client_for, prepare_study, run_toy, start_workers, sweep_runs, wait_all

pytestmark = [
    pytest.mark.slow,
    pytest.mark.xdist_group("services"),
]  # real servers, sweeps or the whole pipeline: minutes, not seconds

COMPLETE = optuna.trial.TrialState.COMPLETE


def test_two_workers_share_one_study_on_postgres(tmp_path, postgres, mlflow_server):
    name = "pg_two_workers"
    prepare_study(postgres, mlflow_server, name)
    wait_all(start_workers(tmp_path, name, 3, postgres, mlflow_server), tmp_path)

    study = optuna.load_study(study_name=name, storage=postgres.url("optuna"))
    trials = study.trials
    assert [t.state for t in trials] == [COMPLETE] * 6  # 2 workers x 3 trials, none lost, none left running
    assert sorted(t.number for t in trials) == list(range(6))  # none duplicated
    assert len({tuple(sorted(t.params.items())) for t in trials}) == 6  # distinct seeds: distinct points
    # each worker's multirun is one MLflow parent run on the server with its 3 trials as children
    client, parents, children = sweep_runs(mlflow_server, name)
    assert len(parents) == 2 and {p.info.status for p in parents} == {"FINISHED"}
    for parent in parents:
        kids = [c for c in children if c.data.tags["mlflow.parentRunId"] == parent.info.run_id]
        assert len(kids) == 3
        assert parent.data.metrics["best_objective"] <= min(c.data.metrics["objective"] for c in kids) + 1e-9
    assert len(children) == 6
    assert sorted(c.data.metrics["objective"] for c in children) == pytest.approx(sorted(t.value for t in trials))
    assert sorted(int(c.data.params["model.width"]) for c in children) == sorted(
        t.params["model.width"] for t in trials
    )
    # the figures and metrics files went to the server's artifact store, not to the workers' disks
    kid = children[0]
    assert {a.path for a in client.list_artifacts(kid.info.run_id)} >= {"figures", "metrics"}
    assert any(mlflow_server.artifacts.rglob("point.png"))
    assert not (tmp_path / "mlartifacts").exists()


def test_pipeline_stage_logs_to_the_mlflow_server(tmp_path, mlflow_server):
    """aerorom-data on the tiny dataset (real XFOIL) logged to the team server, read back through MlflowClient."""
    name = "server_data_stage"
    client = MlflowClient(tracking_uri=mlflow_server.uri)
    client.create_experiment(name)
    done = cli(
        "data",
        "dataset=tiny",
        f"paths.root={tmp_path}",
        "tracking=mlflow",
        f"tracking.uri={mlflow_server.uri}",
        f"tracking.experiment_name={name}",
        f"hydra.run.dir={tmp_path}/outputs",
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    exp = client.get_experiment_by_name(name)
    (run,) = client.search_runs([exp.experiment_id])
    assert run.info.status == "FINISHED" and run.data.tags["stage"] == "data"
    assert run.data.params["dataset.name"] == "tiny"
    assert run.data.metrics["polars_run"] == 4 and run.data.metrics["xfoil_seconds_per_point"] > 0
    assert exp.artifact_location.startswith("mlflow-artifacts:")  # the server keeps the artifacts
    # the resolved config, uploaded through the server into its artifact store and read back through it
    (stored,) = [p for p in mlflow_server.artifacts.rglob("resolved_config.yaml") if run.info.run_id in str(p)]
    fetched = Path(client.download_artifacts(run.info.run_id, "config/resolved_config.yaml", str(tmp_path)))
    assert fetched.read_bytes() == stored.read_bytes() and b"name: tiny" in fetched.read_bytes()
    assert not (tmp_path / "mlflow.db").exists() and not (tmp_path / "mlartifacts").exists()


def test_cluster_launcher_local_mode_children_share_one_parent(tmp_path, empty_store):
    """hydra/launcher=cluster_local (hydra-submitit-launcher's local executor): each job is its own process."""
    run_toy(tmp_path, "toy.x=1,5", "hydra/launcher=cluster_local", "hydra.launcher.timeout_min=5", multirun=True)
    client = client_for(tmp_path)
    exp = client.get_experiment_by_name("toy")
    runs = client.search_runs([exp.experiment_id])
    (parent,) = [r for r in runs if r.data.tags.get("stage") == "multirun"]
    children = [r for r in runs if r.data.tags.get("stage") == "toy"]
    assert len(children) == 2 and parent.info.status == "FINISHED"
    assert all(c.data.tags["mlflow.parentRunId"] == parent.info.run_id for c in children)
    assert sorted(float(c.data.params["toy.x"]) for c in children) == [1.0, 5.0]
    # the jobs ran through submitit, one job folder (pickled job, result, logs) each, in their own processes
    assert len(list((tmp_path / "multirun" / ".submitit").glob("*/*_result.pkl"))) == 2


@pytest.mark.parametrize(("launcher", "target"), [("cluster", "SlurmLauncher"), ("cluster_local", "LocalLauncher")])
def test_cluster_launcher_configs_compose_for_the_stage_apps(launcher, target):
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(config_dir=conf_dir()):
        cfg = compose("config", overrides=[f"hydra/launcher={launcher}"], return_hydra_config=True)
    launcher_cfg = OmegaConf.to_container(cfg.hydra.launcher, resolve=False)
    assert launcher_cfg["_target_"].endswith(f"submitit_launcher.{target}")
    assert launcher_cfg["submitit_folder"] == "${hydra.sweep.dir}/.submitit/%j"  # the jobs' logs stay with the sweep
