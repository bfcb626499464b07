"""Fixtures of the workflow tests, defined once for the folder so that session-scoped ones start once per session:
the throwaway PostgreSQL and MLflow server (tests/helpers/services.py) and two small trained ROMs."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from aerorom.data.tables import read_table
from aerorom.rom.config import ModelConfig
from aerorom.rom.train import fit_pirom
from aerorom.workflow.tracking.registry import log_pirom_model
from aerorom.workflow.tracking.runs import tracked_run
from tests.helpers.processes import compose_toy
from tests.helpers.services import mlflow_server, postgres  # noqa: F401  (fixtures)

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def _own_store_only(monkeypatch):
    """A user's MLFLOW_TRACKING_URI would redirect these runs away from the test's temporary store."""
    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)
    monkeypatch.delenv("MLFLOW_REGISTRY_URI", raising=False)


@pytest.fixture(scope="session")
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


@pytest.fixture
def register_both(tmp_path, two_roms, empty_store):
    """``register_both()`` logs both ROMs as model versions in ``<tmp_path>/mlflow.db``; returns its URI."""

    def _register() -> str:
        cfg = compose_toy(tmp_path)
        for rom_dir, score in two_roms.values():
            with tracked_run(cfg, stage="train") as run:
                log_pirom_model(run, rom_dir, score=score)
        return f"sqlite:///{tmp_path}/mlflow.db"

    return _register
