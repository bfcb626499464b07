"""Scaling out: one Optuna study shared by two sweep workers on a real PostgreSQL, MLflow as a team server, and
the cluster launcher (hydra-submitit-launcher) in its local mode.

The services are real and throwaway (tests/helpers/services.py, scripts/test_services.sh): PostgreSQL on a Unix
socket in a temporary directory, ``mlflow server`` on 127.0.0.1 with that PostgreSQL as its backend store and its
own artifact store. The sweeps run the toy Hydra app (tests/helpers/tracking_app) with ``hparams_search=rom_optuna``,
as tests/workflow/test_optuna.py does on SQLite, so trial bookkeeping is checked independently of training cost.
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
from omegaconf import OmegaConf

from aerorom.apps import conf_dir
from tests.helpers.services import mlflow_server, postgres  # noqa: F401  (fixtures)

APP = Path(__file__).resolve().parents[1] / "helpers" / "tracking_app" / "app.py"
COMPLETE = optuna.trial.TrialState.COMPLETE


def _env(**extra: str) -> dict[str, str]:
    base = {k: v for k, v in os.environ.items() if k not in ("MLFLOW_TRACKING_URI", "OPTUNA_STORAGE")}
    return {**base, "MPLBACKEND": "Agg", **extra}


def worker_args(root: Path, name: str, worker: int, n_trials: int, uri: str, *extra: str) -> list[str]:
    """One sweep worker: its own seed (else two seeded samplers propose the same points) and its own sweep dir
    (the multirun's MLflow parent run is found through a file there)."""
    return [
        sys.executable,
        str(APP),
        "-m",
        f"hydra.searchpath=[file://{conf_dir()}]",
        f"paths.root={root}",
        "hparams_search=rom_optuna",
        f"hydra.sweeper.study_name={name}",
        f"hydra.sweeper.n_trials={n_trials}",
        f"seed={worker}",
        f"hydra.sweep.dir={root}/multirun/{name}-w{worker}-${{now:%H-%M-%S-%f}}",
        f"tracking.uri={uri}",
        f"tracking.experiment_name={name}",
        f"tracking.sweep_experiment_name={name}",
        *extra,
    ]


def start_workers(root, name, n_trials, pg, server, *extra) -> list[subprocess.Popen]:
    logs = root / "logs"
    logs.mkdir(exist_ok=True)
    procs = []
    for worker in (1, 2):
        out = (logs / f"{name}-w{worker}-{time.monotonic_ns()}.log").open("w")
        procs.append(
            subprocess.Popen(
                worker_args(root, name, worker, n_trials, server.uri, *extra),
                cwd=root,
                env=_env(OPTUNA_STORAGE=pg.url("optuna")),
                stdout=out,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
            )
        )
        out.close()
    return procs


def wait_all(procs: list[subprocess.Popen], root: Path, timeout: float = 300) -> None:
    deadline = time.monotonic() + timeout
    try:
        for proc in procs:
            proc.wait(timeout=max(deadline - time.monotonic(), 1))
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait(timeout=30)
    logs = "\n".join(p.read_text()[-1500:] for p in sorted((root / "logs").glob("*.log")))
    assert [p.returncode for p in procs] == [0, 0], logs


def prepare_study(pg, server, name: str) -> optuna.Study:
    """What a team does once before starting workers: the study (and its schema) and the MLflow experiment.

    Created up front so that the workers only load them: two processes creating Optuna's tables at the same
    moment can collide on PostgreSQL. The experiment is created on the server, so its artifacts go to the server's
    store (an experiment the apps create gets a local file: artifact location, see aerorom.workflow.tracking.runs).
    """
    MlflowClient(tracking_uri=server.uri).create_experiment(name)
    return optuna.create_study(study_name=name, storage=pg.url("optuna"), direction="minimize")


def sweep_runs(server, name: str):
    client = MlflowClient(tracking_uri=server.uri)
    exp = client.get_experiment_by_name(name)
    runs = client.search_runs([exp.experiment_id], max_results=1000)
    parents = [r for r in runs if r.data.tags.get("stage") == "multirun"]
    children = [r for r in runs if r.data.tags.get("stage") == "toy"]
    return client, parents, children


def test_two_workers_share_one_study_on_postgres(tmp_path, postgres, mlflow_server):  # noqa: F811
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


def test_interrupted_two_worker_sweep_resumes_on_postgres(tmp_path, postgres, mlflow_server):  # noqa: F811
    name = "pg_interrupted"
    study = prepare_study(postgres, mlflow_server, name)
    procs = start_workers(tmp_path, name, 40, postgres, mlflow_server, "toy.sleep_s=0.4")
    deadline = time.monotonic() + 180
    try:
        while time.monotonic() < deadline:
            if sum(t.state == COMPLETE for t in study.get_trials(deepcopy=False)) >= 4:
                break
            time.sleep(0.5)
        else:
            raise AssertionError("the two workers stored no four trials within 180 s")
    finally:
        for proc in procs:
            proc.send_signal(signal.SIGINT)  # Ctrl-C both workers mid-sweep
        for proc in procs:
            try:
                proc.wait(timeout=60)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=30)
    before = [t for t in study.get_trials() if t.state == COMPLETE]
    assert 4 <= len(before) < 80

    # resumed by the same two workers (any machine with the storage URL could be one), 2 more trials each
    wait_all(start_workers(tmp_path, name, 2, postgres, mlflow_server), tmp_path)
    trials = study.get_trials()
    after = [t for t in trials if t.state == COMPLETE]
    assert len(after) == len(before) + 4
    assert {t.number for t in before} <= {t.number for t in after}  # nothing lost
    assert len({t.number for t in trials}) == len(trials)  # nothing duplicated
    interrupted = [t for t in trials if t.state != COMPLETE]
    # at most the one trial each worker had in flight when stopped, marked FAIL when the sweep resumed
    assert len(interrupted) <= 2 and {t.state for t in interrupted} <= {optuna.trial.TrialState.FAIL}
    # MLflow: 4 parent runs (2 interrupted and closed as KILLED, 2 resumed), every completed trial logged once
    _, parents, children = sweep_runs(mlflow_server, name)
    assert sorted(p.info.status for p in parents) == ["FINISHED", "FINISHED", "KILLED", "KILLED"]
    finished = [c for c in children if c.info.status == "FINISHED"]
    assert len(after) <= len(finished) <= len(after) + 2
    logged = sorted(c.data.metrics["objective"] for c in finished)
    for value in (t.value for t in after):
        assert value == pytest.approx(logged.pop(min(range(len(logged)), key=lambda i: abs(logged[i] - value))))


def test_pipeline_stage_logs_to_the_mlflow_server(tmp_path, mlflow_server):  # noqa: F811
    """aerorom-data on the tiny dataset (real XFOIL) logged to the team server, read back through MlflowClient."""
    name = "server_data_stage"
    client = MlflowClient(tracking_uri=mlflow_server.uri)
    client.create_experiment(name)
    app = Path(sys.executable).parent / "aerorom-data"
    done = subprocess.run(
        [
            str(app),
            "dataset=tiny",
            f"paths.root={tmp_path}",
            "tracking=mlflow",
            f"tracking.uri={mlflow_server.uri}",
            f"tracking.experiment_name={name}",
            f"hydra.run.dir={tmp_path}/outputs",
        ],
        cwd=tmp_path,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=300,
        stdin=subprocess.DEVNULL,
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


def test_cluster_launcher_local_mode_children_share_one_parent(tmp_path, monkeypatch):
    """hydra/launcher=cluster_local (hydra-submitit-launcher's local executor): each job is its own process."""
    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)
    done = subprocess.run(
        [
            sys.executable,
            str(APP),
            "-m",
            f"hydra.searchpath=[file://{conf_dir()}]",
            f"paths.root={tmp_path}",
            "toy.x=1,5",
            "hydra/launcher=cluster_local",
            "hydra.launcher.timeout_min=5",
            f"hydra.sweep.dir={tmp_path}/multirun",
        ],
        cwd=tmp_path,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=300,
        stdin=subprocess.DEVNULL,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    client = MlflowClient(tracking_uri=f"sqlite:///{tmp_path}/mlflow.db")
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
