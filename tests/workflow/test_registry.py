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
from aerorom.workflow.tracking._mlflow_compat import fluent_uri
from aerorom.workflow.tracking.config import CHAMPION_ALIAS, REGISTERED_MODEL
from aerorom.workflow.tracking.registry import PIROMPyfunc, load_champion, load_champion_files, log_pirom_model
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
    champion_model = load_champion(uri)
    # Re 8e5 and 1e6 lie beyond the training box (Re 3e5-5e5): the served model refuses them unless asked for a
    # policy, as PIROM.predict does
    with pytest.raises(Exception, match=r"2 of 4 queries lie outside the model's envelope.*re=800000 outside"):
        champion_model.predict(queries)
    predicted = champion_model.predict(queries, params={"outside": "extrapolate"})
    assert np.isnan(champion_model.predict(queries, params={"outside": "nan"})["cl"].to_numpy()).tolist() == [
        False,
        False,
        True,
        True,
    ]
    cl, cd = PIROM.load(two_roms[best][0]).predict(
        queries.alpha_deg.to_numpy(), queries.camber.to_numpy(), queries.re.to_numpy(), outside="extrapolate"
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


def _register_both(tmp_path, two_roms):
    with initialize_config_dir(config_dir=str(APP_CONF)):
        cfg = compose("app", overrides=[f"hydra.searchpath=[file://{conf_dir()}]", f"paths.root={tmp_path}"])
    for rom_dir, score in two_roms.values():
        with tracked_run(cfg, stage="train") as run:
            log_pirom_model(run, rom_dir, score=score)
    return f"sqlite:///{tmp_path}/mlflow.db"


def test_champion_loads_from_its_files_without_running_artifact_code(tmp_path, two_roms):
    uri = _register_both(tmp_path, two_roms)
    best = min(two_roms, key=lambda n: two_roms[n][1])
    rom = load_champion_files(uri, dest=str(tmp_path / "download"))
    assert rom.predict(4.0, 0.02, 4e5) == PIROM.load(two_roms[best][0]).predict(4.0, 0.02, 4e5)
    assert not list((tmp_path / "mlartifacts").rglob("*.pkl"))  # a model from code: no pickle in the store


def test_a_replaced_champion_artifact_is_refused(tmp_path, two_roms):
    uri = _register_both(tmp_path, two_roms)
    best = min(two_roms, key=lambda n: two_roms[n][1])
    other = next(n for n in two_roms if n != best)
    for stored in (tmp_path / "mlartifacts").rglob("pirom.pt"):
        if PIROM.load(stored.parent).name == best:  # swap the champion's weights for the other model's
            stored.write_bytes((two_roms[other][0] / "pirom.pt").read_bytes())
    with pytest.raises(ValueError, match="does not match"):
        load_champion_files(uri, dest=str(tmp_path / "download"))


def test_models_registered_before_the_layout_move_still_load(tmp_path, two_roms):
    """A version logged as a pickled object whose class path is the old ``aerorom.tracking.PIROMPyfunc``."""
    with initialize_config_dir(config_dir=str(APP_CONF)):
        cfg = compose("app", overrides=[f"hydra.searchpath=[file://{conf_dir()}]", f"paths.root={tmp_path}"])
    rom_dir = two_roms["longer"][0]
    uri = f"sqlite:///{tmp_path}/mlflow.db"
    with tracked_run(cfg, stage="train") as run, fluent_uri(run.tracking_uri):
        mlflow.start_run(run_id=run.run_id)
        info = mlflow.pyfunc.log_model(name="pirom", python_model=PIROMPyfunc(), artifacts={"pirom": str(rom_dir)})
        mlflow.end_run()
        run.client.update_run(run.run_id, status="RUNNING")
    (pickled,) = (tmp_path / "mlartifacts").rglob("python_model.pkl")
    # exactly what the pre-move pickle held: an argument-less instance of the class at its old import path
    pickled.write_bytes(b"\x80\x04caerorom.tracking\nPIROMPyfunc\n)\x81.")
    with fluent_uri(uri):
        old = mlflow.pyfunc.load_model(info.model_uri)
    queries = pd.DataFrame({"alpha_deg": [2.0], "camber": [0.02], "re": [5e5]})
    cl, _ = PIROM.load(rom_dir).predict(2.0, 0.02, 5e5)
    assert old.predict(queries)["cl"].iloc[0] == pytest.approx(cl, rel=1e-12)
