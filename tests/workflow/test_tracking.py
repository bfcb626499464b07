"""aerorom.tracking against a real MLflow SQLite store, through a real Hydra app (tests/helpers/tracking_app).

Single runs, multiruns with the basic launcher (jobs in this process) and the joblib launcher (jobs in worker
processes), tracking=none, naming. Failing, killed and interrupted runs and bad tracking input:
tests/workflow/test_robustness.py.
"""

from __future__ import annotations

import json
import math
import os
import shutil

import pytest
from omegaconf import OmegaConf

from aerorom.workflow.tracking.config import flatten_config, resolve_tracking_uri
from aerorom.workflow.tracking.provenance import dataset_hash
from aerorom.workflow.tracking.runs import tracked_run
from tests.helpers.processes import client_for, compose_toy, run_toy, runs_of

LR_TERM = (math.log10(0.003) + 2.5) ** 2  # the toy objective's learning-rate term at the default model.lr


@pytest.mark.slow
def test_single_run_logs_params_metrics_tags_and_artifacts(tmp_path, empty_store):
    run_toy(tmp_path, "toy.x=3", "toy.y=1")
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


@pytest.mark.slow
def test_basic_launcher_multirun_is_one_parent_with_a_child_per_job(tmp_path, empty_store):
    run_toy(tmp_path, "toy.x=0,2", multirun=True)
    client = client_for(tmp_path)
    runs = runs_of(client, "toy")
    parents = [r for r in runs if r.data.tags.get("stage") == "multirun"]
    children = [r for r in runs if r.data.tags.get("stage") == "toy"]
    assert len(parents) == 1 and len(children) == 2
    assert {c.data.tags["mlflow.parentRunId"] for c in children} == {parents[0].info.run_id}
    assert sorted(c.data.metrics["x"] for c in children) == [0.0, 2.0]
    assert parents[0].info.status == "FINISHED"
    assert "toy.x=0,2" in parents[0].data.tags["sweep_overrides"]


@pytest.mark.slow
def test_joblib_launcher_children_in_worker_processes_find_their_parent(tmp_path, empty_store):
    run_toy(tmp_path, "toy.x=1,5", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2", multirun=True)
    client = client_for(tmp_path)
    runs = runs_of(client, "toy")
    (parent,) = [r for r in runs if r.data.tags.get("stage") == "multirun"]
    children = [r for r in runs if r.data.tags.get("stage") == "toy"]
    assert len(children) == 2
    assert all(c.data.tags["mlflow.parentRunId"] == parent.info.run_id for c in children)
    assert sorted(c.data.metrics["objective"] for c in children) == pytest.approx([4.0 + LR_TERM, 20.0 + LR_TERM])


@pytest.mark.slow
def test_tracking_none_logs_nothing_but_the_app_still_runs(tmp_path):
    run_toy(tmp_path, "tracking=none", "toy.x=1")
    assert not (tmp_path / "mlflow.db").exists()
    assert json.loads(next((tmp_path / "metrics" / "toy").glob("*.json")).read_text())["objective"] == pytest.approx(
        4.0 + LR_TERM
    )


@pytest.mark.slow
def test_long_param_values_are_cut_to_mlflow_limit(tmp_path, empty_store):
    cfg = compose_toy(tmp_path, f"+toy.note={'n' * 7000}")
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


@pytest.mark.slow
def test_stage_runs_follow_the_naming_scheme_with_readable_names_and_described_experiments(
    tmp_path, make_cfg, empty_store
):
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


def test_a_process_opens_a_store_once_and_a_replaced_file_afresh(tmp_path, empty_store):
    """A multirun's jobs share one client on the store; a database file replaced since gets a client of its own."""
    from aerorom.workflow.tracking.store import open_client

    uri = f"sqlite:///{empty_store}"
    first = open_client(uri)
    assert open_client(uri) is first
    copy = tmp_path / "restored.db"
    shutil.copyfile(empty_store, copy)
    os.replace(copy, empty_store)  # a store restored from a backup: another file at the same path
    again = open_client(uri)
    assert again is not first
    assert [e.name for e in again.search_experiments()] == ["Default"]
