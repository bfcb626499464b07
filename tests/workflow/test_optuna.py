"""hparams_search=rom_optuna through the real hydra-optuna-sweeper and a real SQLite Optuna storage.

The sweeps run the toy Hydra app (tests/helpers/tracking_app, with the ROM group's searchable keys), so the search
space, storage and seeding are checked independently of training cost. Stopping, killing and resuming sweeps:
tests/workflow/test_robustness.py.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import optuna
import pytest

from tests.helpers.processes import BIN, clean_env, client_for, completed, new_store_at, run_sweep, study_at

pytestmark = pytest.mark.slow  # real servers, sweeps or the whole pipeline: minutes, not seconds


def test_seeded_sampler_proposes_the_same_trials(tmp_path, _empty_store_template):
    first, second = tmp_path / "a", tmp_path / "b"
    for root in (first, second):
        new_store_at(root / "mlflow.db", _empty_store_template)
        run_sweep(root, 3, "seed=7")
    assert [t.params for t in study_at(first).trials] == [t.params for t in study_at(second).trials]


def test_rom_optuna_sweeps_the_real_train_app_and_resumes(tmp_path, empty_store):
    """`aerorom-train -m hparams_search=rom_optuna` on the committed dataset (epochs pinned small), then resumed."""
    repo = Path(__file__).resolve().parents[2]
    shutil.copytree(repo / "data" / "processed" / "paper", tmp_path / "data" / "processed" / "paper")
    train = BIN / "aerorom-train"
    # a fixed override removes the key from the search space: keeps each trial to a few seconds
    args = [
        str(train),
        "-m",
        "hparams_search=rom_optuna",
        f"paths.root={tmp_path}",
        "model.epochs=20",
        "model.batch_size=0",
        f"hydra.sweep.dir={tmp_path}/multirun/${{now:%H-%M-%S-%f}}",
    ]
    env = clean_env(OMP_NUM_THREADS="1")
    for n_trials in (2, 1):
        done = subprocess.run(
            args + [f"hydra.sweeper.n_trials={n_trials}"],
            cwd=tmp_path,
            env=env,
            capture_output=True,
            text=True,
            timeout=400,
        )
        assert done.returncode == 0, done.stderr[-3000:]
    study = optuna.load_study(study_name="rom_iteration2", storage=f"sqlite:///{tmp_path}/optuna.db")
    trials = completed(study)
    assert len(trials) == 3
    assert {"model.width", "model.depth", "model.activation", "model.lr", "model.weight_decay"} <= set(trials[0].params)
    assert "model.epochs" not in trials[0].params
    # the trials' objective is the validation objective each train run logged, and nothing touched <root>/models
    client = client_for(tmp_path)
    exp = client.get_experiment_by_name("aerorom-sweeps")
    children = [r for r in client.search_runs([exp.experiment_id]) if r.data.tags["stage"] == "train"]
    assert sorted(r.data.metrics["val_objective"] for r in children) == pytest.approx(sorted(t.value for t in trials))
    assert all(r.data.tags["experiment"] == "rom_optuna" for r in children)
    assert not (tmp_path / "models").exists()
    # a sweep's trials are not deployments: no model version, so `champion` cannot move to a trial's model
    assert client.search_model_versions("name='aerorom-pirom-paper'") == []
