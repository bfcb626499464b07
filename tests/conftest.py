"""Shared test fixtures: compose the project's real Hydra config with all outputs under the test's tmp dir."""

from __future__ import annotations

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

from aerorom.apps import conf_dir


@pytest.fixture
def make_cfg(tmp_path: Path):
    """``make_cfg("dataset=tiny", ...)`` -> the primary config with ``paths.root=<tmp_path>`` and tracking off.

    Pass ``"tracking=mlflow"`` to log into a real SQLite MLflow store under ``tmp_path``.
    """

    def _make(*overrides: str):
        with initialize_config_dir(config_dir=conf_dir()):
            return compose("config", overrides=[f"paths.root={tmp_path}", "tracking=none", *overrides])

    return _make
