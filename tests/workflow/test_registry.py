"""The PI-ROM as a registered MLflow pyfunc model: champion alias on the best score, same predictions as PIROM.load.

The ``two_roms`` fixture is in tests/workflow/conftest.py; loading the champion without pickle and refusing a
tampered one: tests/workflow/test_robustness.py.
"""

from __future__ import annotations

import os

import mlflow
import numpy as np
import pandas as pd
import pytest

from aerorom.rom import PIROM
from aerorom.workflow.tracking.config import CHAMPION_ALIAS, REGISTERED_MODEL
from aerorom.workflow.tracking.registry import load_champion, log_pirom_model
from aerorom.workflow.tracking.runs import tracked_run
from tests.helpers.processes import client_for, compose_toy


@pytest.mark.slow
def test_registered_champion_predicts_like_pirom_load(tmp_path, two_roms, capfd, empty_store):
    cfg = compose_toy(tmp_path)
    versions = {}
    for name, (rom_dir, score) in two_roms.items():
        with tracked_run(cfg, stage="train") as run:
            versions[name] = log_pirom_model(run, rom_dir, score=score)
    # MLflow predicts the logged input example: it lies inside the model's envelope, so no warning
    assert "Failed to validate serving input example" not in capfd.readouterr().err
    uri = f"sqlite:///{tmp_path}/mlflow.db"
    client = client_for(tmp_path)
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


@pytest.mark.slow
def test_non_finite_score_is_refused(tmp_path, two_roms, empty_store):
    cfg = compose_toy(tmp_path)
    with tracked_run(cfg, stage="train") as run:
        with pytest.raises(ValueError, match="val_objective.*finite"):
            log_pirom_model(run, two_roms["short"][0], score=float("nan"))
        with pytest.raises(FileNotFoundError, match="ROM directory"):
            log_pirom_model(run, tmp_path / "nope", score=1.0)
