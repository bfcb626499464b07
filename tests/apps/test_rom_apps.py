"""aerorom-train and aerorom-evaluate on a tiny synthetic dataset: real Hydra config, real MLflow SQLite, real XFOIL
for the speed benchmark, real NeuralFoil for the comparison."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import torch
from mlflow.tracking import MlflowClient

from aerorom.apps import evaluate as evaluate_app
from aerorom.apps import train as train_app
from aerorom.config import ConfigError
from aerorom.rom import PIROM
from aerorom.workflow.metrics_files import read_metrics
from aerorom.workflow.report.tables import ROM_METRICS
from tests.helpers.synthetic import synthetic_polars

torch.set_num_threads(1)
SMALL = ["model.width=8", "model.epochs=60", "model.eval_every=5", "model.lr=0.01"]
EVALUATE_SMALL = ["evaluate.n_single=200", "evaluate.n_batch=500", "evaluate.repeats=2", "evaluate.xfoil_repeats=1"]


def _write_dataset(root, name="tiny"):
    df = synthetic_polars(res=(3e5, 5e5, 8e5, 1e6))
    df["split"] = np.where(df["re"] == 1e6, "test", np.where(df["re"] == 5e5, "val", "train"))
    out = root / "data" / "processed" / name
    out.mkdir(parents=True)
    for split, frame in df.groupby("split"):
        frame.drop(columns="split").to_csv(out / f"{split}.csv", index=False)
    return df


@pytest.mark.slow
def test_train_then_evaluate_with_mlflow(make_cfg, tmp_path, empty_store):
    _write_dataset(tmp_path)
    cfg = make_cfg("dataset=tiny", "model=iteration2", "tracking=mlflow", *SMALL, *EVALUATE_SMALL)
    objective = train_app.main(cfg)
    train_metrics = json.loads((tmp_path / "metrics" / "train" / "iteration2.json").read_text())
    assert objective == pytest.approx(train_metrics["val_objective"]) and objective > 0
    assert train_metrics["val_objective"] == pytest.approx(
        train_metrics["val_cl_nmape"] + train_metrics["val_cd_nmape"]
    )
    rom = PIROM.load(tmp_path / "models" / "iteration2")
    assert rom.envelope["re"] == (3e5, 8e5) and rom.metrics == train_metrics
    assert (tmp_path / "models" / "iteration2" / "history.csv").is_file()

    metrics = evaluate_app.main(cfg)
    saved = read_metrics(tmp_path / "metrics" / "evaluate" / "iteration2.json")
    assert saved == pytest.approx(metrics)
    for key in (
        *ROM_METRICS,
        "neuralfoil_test_cl_mae",
        "neuralfoil_xlarge_test_cl_mae",
        "neuralfoil_xxxlarge_test_cl_mae",
        "neuralfoil_xxxlarge_test_cd_mae",
        "grid_cd_min",
        "grid_cl_jump_alpha_deg",
        "grid_cl_refine_ratio",
    ):
        assert np.isfinite(metrics[key]), key
    assert metrics["test_out_of_envelope_frac"] == 1.0  # the test Re lies outside the training range
    assert metrics["xfoil_query_ms"] > 1.0 and metrics["speedup_vs_xfoil"] > 10
    assert metrics["grid_cd_nonpositive"] == 0 and metrics["grid_cd_min"] > 0
    figures = tmp_path / "reports" / "figures" / "rom" / "iteration2"
    for name in ("parity", "polars", "error_heatmaps", "lift_surface", "prediction_time", "training_history"):
        assert (figures / f"{name}.png").stat().st_size > 5_000, name
    per_airfoil = pd.read_csv(figures / "per_airfoil.csv")
    assert sorted(per_airfoil["airfoil"]) == ["NACA0012", "NACA1412", "NACA2412", "NACA4412"]
    assert per_airfoil["n"].sum() == metrics["test_n"]
    assert pd.read_csv(figures / "per_re.csv")["re"].tolist() == [1e6]
    assert metrics["neuralfoil_test_cl_mae"] == metrics["neuralfoil_xlarge_test_cl_mae"]
    per_re = pd.read_csv(figures / "compare_per_re.csv")
    assert {"rom_cl_mae", "neuralfoil_xlarge_cl_mae", "neuralfoil_xxxlarge_cd_mae"} <= set(per_re.columns)
    assert pd.read_csv(figures / "compare_per_camber.csv")["n"].sum() == metrics["test_n"]
    targets = pd.read_csv(figures / "targets.csv")
    assert "test_cl_mae" in set(targets["metric"])

    uri = f"sqlite:///{tmp_path}/mlflow.db"
    runs = MlflowClient(tracking_uri=uri).search_runs(
        [e.experiment_id for e in MlflowClient(tracking_uri=uri).search_experiments()]
    )
    stages = {r.data.tags.get("stage"): r for r in runs}
    assert set(stages) >= {"train", "evaluate"}
    assert stages["train"].data.metrics["val_objective"] == pytest.approx(objective)
    assert stages["evaluate"].data.metrics["test_cl_mae"] == pytest.approx(metrics["test_cl_mae"])


@pytest.mark.slow
def test_physics_and_iteration1_variants_train(make_cfg, tmp_path):
    _write_dataset(tmp_path)
    physics = train_app.main(make_cfg("dataset=tiny", "model=physics"))
    iteration1 = train_app.main(make_cfg("dataset=tiny", "model=iteration1", *SMALL))
    for name, objective in (("physics", physics), ("iteration1", iteration1)):
        saved = json.loads((tmp_path / "metrics" / "train" / f"{name}.json").read_text())
        assert objective == pytest.approx(saved["val_objective"]) and objective > 0
    assert PIROM.load(tmp_path / "models" / "physics").network is None
    assert PIROM.load(tmp_path / "models" / "iteration1").positive_drag is False


@pytest.mark.slow
def test_bad_config_and_missing_inputs_are_clear(make_cfg, tmp_path):
    with pytest.raises(ConfigError, match=r"model\.width"):
        train_app.main(make_cfg("dataset=tiny", "model.width=0"))
    with pytest.raises(ConfigError, match=r"evaluate\.n_single"):
        evaluate_app.main(make_cfg("dataset=tiny", "evaluate.n_single=0"))
    with pytest.raises(FileNotFoundError, match="train.csv"):
        train_app.main(make_cfg("dataset=tiny"))
    with pytest.raises(FileNotFoundError, match="meta.json"):
        evaluate_app.main(make_cfg("dataset=tiny"))


@pytest.mark.slow
def test_the_wing_seed_ensemble_trains_scores_one_held_out_member_and_evaluates(make_cfg, tmp_path):
    _write_dataset(tmp_path)
    small = ["model.width=8", "model.depth=2", "model.epochs=20", "model.lbfgs_steps=5", "model.eval_every=5"]
    members = ["model.ensemble_size=3", "model.ensemble_workers=2"]  # the tasks in two processes
    cfg = make_cfg("dataset=tiny", "model=wing", *small, *members, *EVALUATE_SMALL, "evaluate.neuralfoil=false")
    objective = train_app.main(cfg)
    saved = json.loads((tmp_path / "metrics" / "train" / "wing.json").read_text())
    assert objective == pytest.approx(saved["val_objective"]) and saved["ensemble_size"] == 3
    assert saved["refit_n"] > saved["train_n"]  # every member trained on train + val
    assert (tmp_path / "models" / "wing" / "ensemble.json").is_file()
    history = pd.read_csv(tmp_path / "models" / "wing" / "history.csv")
    assert history["val_loss"].notna().all()  # the held-out member's curve
    metrics = evaluate_app.main(cfg)
    assert metrics["grid_cd_nonpositive"] == 0 and np.isfinite(metrics["test_cl_mae"])
    assert metrics["rom_query_us"] > 0
