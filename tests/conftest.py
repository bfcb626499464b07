"""Shared test fixtures: compose the project's real Hydra config with all outputs under the test's tmp dir, and a
new MLflow store for a test's runs."""

from __future__ import annotations

import os
import sqlite3
from contextlib import closing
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


@pytest.fixture(scope="session")
def _empty_store_template(tmp_path_factory) -> Path:
    """A real MLflow SQLite store as an app's first start makes it (MLflow's schema, every migration, its Default
    experiment; no runs), made once per session by the project's own ``open_client``."""
    from aerorom.workflow.tracking.store import open_client

    made = tmp_path_factory.mktemp("store-template")
    here = Path.cwd()
    os.chdir(made)  # MLflow records its Default experiment's artifact folder under the cwd, as for an app started here
    try:
        open_client(f"sqlite:///{made / 'made.db'}")
    finally:
        os.chdir(here)
    template = made / "mlflow.db"
    with closing(sqlite3.connect(made / "made.db")) as source, closing(sqlite3.connect(template)) as copy:
        source.backup(copy)  # a consistent snapshot whatever the journal mode
    return template


@pytest.fixture
def empty_store(tmp_path: Path, _empty_store_template: Path) -> Path:
    """``<tmp_path>/mlflow.db``: a new MLflow store, ready before the test starts its apps (the store the apps and
    ``client_for(tmp_path)`` use).

    MLflow's schema migrations take ~1.2 s CPU in an app's process and ~1.9 s in the test's; a copy of a store made
    once per session takes milliseconds. Tests about creating a store (several apps creating it at once, nothing
    created before a refusal) do not take this fixture.
    """
    from tests.helpers.processes import new_store_at

    return new_store_at(tmp_path / "mlflow.db", _empty_store_template)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """The slow tests first, in their order: pytest-xdist hands tests out in collection order, so the last ones a
    worker takes are short ones and the workers finish together; in file order, a long test taken late kept one
    core busy while the other idled."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)
