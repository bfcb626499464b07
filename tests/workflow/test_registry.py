"""The PI-ROM as a registered MLflow pyfunc model: champion alias on the best score, same predictions as PIROM.load."""

from __future__ import annotations

import os
from pathlib import Path

import mlflow
import numpy as np
import pandas as pd
import pytest
import torch
from hydra import compose, initialize_config_dir
from mlflow.tracking import MlflowClient

from aerorom.apps import conf_dir
from aerorom.data.tables import read_table
from aerorom.rom import PIROM
from aerorom.rom.config import ModelConfig
from aerorom.rom.train import fit_pirom
from aerorom.workflow.tracking.config import CHAMPION_ALIAS, REGISTERED_MODEL
from aerorom.workflow.tracking.registry import load_champion, log_pirom_model
from aerorom.workflow.tracking.runs import tracked_run

REPO = Path(__file__).resolve().parents[2]
APP_CONF = Path(__file__).resolve().parents[1] / "helpers" / "tracking_app"


@pytest.fixture(scope="module")
def two_roms(tmp_path_factory):
    """Two small ROMs trained on the committed paper dataset (a few dozen epochs: seconds)."""
    torch.set_num_threads(1)
    data = REPO / "data" / "processed" / "paper"
    train, val = read_table(data, "train"), read_table(data, "val")
    root = tmp_path_factory.mktemp("roms")
    out = {}
    for name, epochs in (("short", 10), ("longer", 60)):
        rom, _ = fit_pirom(train, val, ModelConfig(name=name, epochs=epochs, width=8), seed=0)
        out[name] = (rom.save(root / name), rom.metrics["val_objective"])
    return out


@pytest.fixture(autouse=True)
def _own_store_only(monkeypatch):
    """A user's MLFLOW_TRACKING_URI would redirect these runs away from the test's temporary store."""
    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)
    monkeypatch.delenv("MLFLOW_REGISTRY_URI", raising=False)


def test_registered_champion_predicts_like_pirom_load(tmp_path, two_roms):
    with initialize_config_dir(config_dir=str(APP_CONF)):
        cfg = compose("app", overrides=[f"hydra.searchpath=[file://{conf_dir()}]", f"paths.root={tmp_path}"])
    versions = {}
    for name, (rom_dir, score) in two_roms.items():
        with tracked_run(cfg, stage="train") as run:
            versions[name] = log_pirom_model(run, rom_dir, score=score)
    uri = f"sqlite:///{tmp_path}/mlflow.db"
    client = MlflowClient(tracking_uri=uri, registry_uri=uri)
    best = min(two_roms, key=lambda n: two_roms[n][1])
    champion = client.get_model_version_by_alias(REGISTERED_MODEL, CHAMPION_ALIAS)
    assert str(champion.version) == versions[best]
    assert champion.tags["variant"] == best and champion.tags["score_name"] == "val_objective"
    # the run that logged the model stays FINISHED (logging the model does not end or reopen it)
    assert client.get_run(champion.run_id).info.status == "FINISHED"

    queries = pd.DataFrame(
        {"alpha_deg": [-3.0, 0.0, 4.5, 12.0], "camber": [0.0, 0.02, 0.04, 0.01], "re": [3e5, 5e5, 8e5, 1e6]}
    )
    predicted = load_champion(uri).predict(queries)
    cl, cd = PIROM.load(two_roms[best][0]).predict(
        queries.alpha_deg.to_numpy(), queries.camber.to_numpy(), queries.re.to_numpy()
    )
    np.testing.assert_allclose(predicted["cl"].to_numpy(), cl, rtol=1e-12)
    np.testing.assert_allclose(predicted["cd"].to_numpy(), cd, rtol=1e-12)
    assert "MLFLOW_TRACKING_URI" not in os.environ  # logging/loading left no process-wide redirect behind
    # the same model through the generic MLflow entry point, by version
    by_version = mlflow.pyfunc.load_model(client.get_model_version_download_uri(REGISTERED_MODEL, versions[best]))
    with pytest.raises(Exception, match="camber"):
        by_version.predict(queries.drop(columns=["camber"]))


def test_non_finite_score_is_refused(tmp_path, two_roms):
    with initialize_config_dir(config_dir=str(APP_CONF)):
        cfg = compose("app", overrides=[f"hydra.searchpath=[file://{conf_dir()}]", f"paths.root={tmp_path}"])
    with tracked_run(cfg, stage="train") as run:
        with pytest.raises(ValueError, match="val_objective.*finite"):
            log_pirom_model(run, two_roms["short"][0], score=float("nan"))
        with pytest.raises(FileNotFoundError, match="ROM directory"):
            log_pirom_model(run, tmp_path / "nope", score=1.0)
