"""A tiny end-to-end run of the real apps (train -> evaluate -> simulate -> report) into a temporary SQLite MLflow
store, read back with MlflowClient; a simulate multirun is one parent run with a child per job."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from mlflow.tracking import MlflowClient

from aerorom.workflow.metrics_files import read_metrics
from aerorom.workflow.report.tables import LAP_METRICS, ROM_METRICS
from aerorom.workflow.tracking.config import CHAMPION_ALIAS
from aerorom.workflow.tracking.provenance import dataset_hash
from tests.helpers.processes import new_store_at

pytestmark = [
    pytest.mark.slow,
    pytest.mark.xdist_group("e2e"),
]  # real servers, sweeps or the whole pipeline: minutes, not seconds

REPO = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
SMALL = [
    "model.epochs=40",
    "model.width=8",
    "evaluate.n_single=200",
    "evaluate.n_batch=2000",
    "evaluate.repeats=1",
    "evaluate.xfoil_repeats=1",
    "evaluate.neuralfoil=false",
    "sim.method=qss",
    "sim.compare_fixed=false",
]


def app(root: Path, name: str, *overrides: str) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "MLFLOW_TRACKING_URI"}
    env.update(MPLBACKEND="Agg", OMP_NUM_THREADS="1")
    done = subprocess.run(
        [
            str(BIN / f"aerorom-{name}"),
            f"paths.root={root}",
            f"paths.tracks_dir={REPO.parent / 'shared' / 'tracks'}",
            *SMALL,
            *overrides,
        ],
        cwd=root,
        env=env,
        capture_output=True,
        text=True,
        timeout=400,
    )
    assert done.returncode == 0, f"aerorom-{name} failed:\n{done.stderr[-4000:]}"
    return done


@pytest.fixture(scope="module")
def pipeline(tmp_path_factory, _empty_store_template):
    """Run the stages once on the committed (processed) paper dataset with tiny training and benchmark sizes."""
    root = tmp_path_factory.mktemp("e2e")
    new_store_at(root / "mlflow.db", _empty_store_template)
    for dataset in ("paper", "wing"):  # the ROM's data, and the plant's XFOIL table
        shutil.copytree(REPO / "data" / "processed" / dataset, root / "data" / "processed" / dataset)
    app(root, "train", "model=iteration2")
    app(root, "evaluate", "model=iteration2")
    app(
        root,
        "simulate",
        "experiment=iteration3",
        "track=sprint",
        f"publish.metrics_file={root}/metrics/simulate/iteration3/sprint.json",
    )
    app(
        root,
        "simulate",
        "-m",
        "experiment=fixed,drs",
        "track=sprint",
        f"hydra.sweep.dir={root}/multirun/sim",
        "publish.metrics_file=${paths.metrics_dir}/simulate/${experiment_name}/sprint.json",
    )
    app(root, "report")
    return root


def runs(root: Path, experiment: str):
    client = MlflowClient(tracking_uri=f"sqlite:///{root}/mlflow.db")
    exp = client.get_experiment_by_name(experiment)
    assert exp is not None, f"no MLflow experiment {experiment!r}"
    return client, client.search_runs([exp.experiment_id])


def test_train_and_evaluate_runs_carry_params_tags_and_every_rom_metric(pipeline):
    client, found = runs(pipeline, "aerorom")
    by_stage = {r.data.tags["stage"]: r for r in found}
    assert {"train", "evaluate", "report"} <= set(by_stage)
    train, evaluate = by_stage["train"], by_stage["evaluate"]
    assert train.data.params["model.epochs"] == "40" and train.data.params["model.name"] == "iteration2"
    assert train.data.tags["model_variant"] == "iteration2"
    expected_hash = dataset_hash(pipeline / "data" / "processed" / "paper")
    assert train.data.tags["dataset_hash"] == expected_hash == evaluate.data.tags["dataset_hash"]
    assert "val_objective" in train.data.metrics
    assert set(ROM_METRICS) <= set(evaluate.data.metrics)
    on_disk = read_metrics(pipeline / "metrics" / "evaluate" / "iteration2.json")
    for key in ROM_METRICS:  # the same numbers in MLflow and in DVC's metrics file
        assert evaluate.data.metrics[key] == pytest.approx(on_disk[key])
    champion = client.get_model_version_by_alias("aerorom-pirom-paper", CHAMPION_ALIAS)  # one name per dataset
    assert champion.run_id == train.info.run_id
    assert train.info.run_name == "train · iteration2" and evaluate.info.run_name == "evaluate · iteration2"
    contexts = {
        i.dataset.name: {t.key: t.value for t in i.tags}["mlflow.data.context"] for i in train.inputs.dataset_inputs
    }
    assert contexts == {"paper/train": "training", "paper/val": "validation"}  # the UI's Dataset column


def test_simulate_run_logs_every_lap_metric_under_its_experiment(pipeline):
    _, found = runs(pipeline, "aerorom")
    (lap,) = [r for r in found if r.data.tags["experiment"] == "iteration3"]
    assert lap.data.tags["iteration"] == "3" and lap.data.tags["stage"] == "simulate"
    assert lap.data.params["controller.kind"] == "objective"
    assert set(LAP_METRICS) <= set(lap.data.metrics)
    on_disk = json.loads((pipeline / "metrics" / "simulate" / "iteration3" / "sprint.json").read_text())
    assert lap.data.metrics["lap_time_s"] == pytest.approx(on_disk["lap_time_s"])


def test_simulate_multirun_is_a_parent_with_one_child_per_job(pipeline):
    _, found = runs(pipeline, "aerorom-sweeps")
    (parent,) = [r for r in found if r.data.tags["stage"] == "multirun"]
    children = [r for r in found if r.data.tags.get("mlflow.parentRunId") == parent.info.run_id]
    assert sorted(c.data.tags["experiment"] for c in children) == ["drs", "fixed"]
    assert all(c.info.status == "FINISHED" and "lap_time_s" in c.data.metrics for c in children)


def test_report_shows_this_run_beside_the_source_study(pipeline):
    text = (pipeline / "reports" / "report.md").read_text()
    evaluate = read_metrics(pipeline / "metrics" / "evaluate" / "iteration2.json")
    assert "26.58" in text and f"{evaluate['speedup_vs_xfoil']:.4g}" in text
    assert "### sprint" in text and "iteration3" in text
    assert "Missing measurements" not in text  # every contract metric was written


def test_the_iterations_sit_side_by_side_in_the_study_experiment(pipeline):
    client, found = runs(pipeline, "study")
    parents = {r.info.run_name: r for r in found if r.data.tags["track"] == "all"}
    assert set(parents) == {"iteration3", "fixed", "drs"}
    it3 = parents["iteration3"]
    assert it3.data.tags["iteration"] == "3" and it3.data.tags["model_variant"] == "iteration2"
    assert it3.data.tags["controller"] == "objective"
    on_disk = read_metrics(pipeline / "metrics" / "evaluate" / "iteration2.json")
    lap = json.loads((pipeline / "metrics" / "simulate" / "iteration3" / "sprint.json").read_text())
    for key in ("test_cd_mae", "test_cl_r2", "speedup_vs_xfoil"):  # the ROM's accuracy and speed ...
        assert it3.data.metrics[key] == pytest.approx(on_disk[key])
    for key in ("lap_time_s", "energy_drag_kj"):  # ... beside its laps (mean over tracks; one track here)
        assert it3.data.metrics[key] == pytest.approx(lap[key])
        assert it3.data.metrics[f"sprint/{key}"] == pytest.approx(lap[key])
    assert "test_cd_mae" not in parents["fixed"].data.metrics  # a fixed wing decides with no ROM
    (child,) = [r for r in found if r.data.tags.get("mlflow.parentRunId") == it3.info.run_id]
    assert child.info.run_name == "iteration3 · sprint" and child.data.tags["track"] == "sprint"
    # re-running the report replaces the study runs instead of duplicating them
    app(pipeline, "report")
    _, again = runs(pipeline, "study")
    assert sorted(r.info.run_name for r in again) == sorted(r.info.run_name for r in found)
