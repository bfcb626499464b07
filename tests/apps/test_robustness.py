"""Hostile but fair use of the apps, through their real console scripts and the compose API: every bad input stops
the app with one clear line naming it, a non-zero exit, and nothing written where it should not be.

Issue 12 case -> test (module), for the apps:

- Bad overrides name the key -> test_a_bad_config_value_is_one_line_and_exit_1,
    test_bad_values_and_keys_fail_naming_them, test_a_real_app_stops_at_start_on_a_bad_override,
    test_bad_config_is_rejected_naming_the_key (here);
    per group: test_bad_dataset_config_names_the_key (tests/apps/test_data_apps.py),
    test_bad_config_and_missing_inputs_are_clear (tests/apps/test_rom_apps.py), test_csv_track_needs_a_path
    (tests/apps/test_simulate_app.py), test_bad_model_config_is_named (tests/rom/test_robustness.py)
- paths.root=/ (or any root that is not a project) writes nothing
    -> test_a_root_that_is_not_a_project_is_refused_before_anything_is_written,
    test_a_root_that_is_a_file_is_refused_before_anything_is_written,
    test_missing_inputs_fail_before_the_mlflow_store_is_created (here)
- +hydra.callbacks.x._target_= reaching the file system; only whitelisted targets
    -> test_a_config_cannot_instantiate_targets_outside_the_whitelist (here)
- `aerorom-simulate vehicle.power_w=0 track=circle sim.method=qss` exited 0 with a lap time
    -> test_a_car_without_power_gets_an_error_not_a_lap_time (here); in the solvers: tests/simulation/test_robustness.py
- The full traceback only on request, and help without warnings -> test_the_full_traceback_is_there_on_request,
    test_every_app_help_says_what_it_does_and_prints_no_warning (here)
"""

from __future__ import annotations

import os
import sqlite3
from contextlib import closing
from pathlib import Path

import pytest
from hydra.errors import ConfigCompositionException, MissingConfigException

from aerorom.apps.simulate import simulate
from aerorom.config import ConfigError, validate
from aerorom.rom.config import ModelConfig
from aerorom.rom.ensemble import load_model
from aerorom.workflow.metrics_files import read_metrics
from aerorom.workflow.tracking.store import check_sqlite_store
from tests.helpers.processes import cli, fill, new_store_at, small_disk
from tests.helpers.sim import REPO, TRACKS_DIR, sim_overrides


@pytest.mark.slow
def test_a_bad_config_value_is_one_line_and_exit_1(tmp_path):
    done = cli("train", f"paths.root={tmp_path}", "model.width=-3", cwd=tmp_path)
    assert done.returncode == 1
    assert "model.width must be >= 1, got -3" in done.stderr
    assert "Traceback" not in done.stderr and len(done.stderr.strip().splitlines()) == 2  # the error and the hint
    assert not (tmp_path / "mlflow.db").exists()


@pytest.mark.slow
def test_the_full_traceback_is_there_on_request(tmp_path):
    done = cli("train", f"paths.root={tmp_path}", "model.width=-3", cwd=tmp_path, AEROROM_TRACEBACK="1")
    assert done.returncode == 1 and "Traceback" in done.stderr


@pytest.mark.slow
@pytest.mark.parametrize("root", ["/", "/does/not/exist"])
def test_a_root_that_is_not_a_project_is_refused_before_anything_is_written(tmp_path, root):
    done = cli("simulate", f"paths.root={root}", cwd=tmp_path)
    assert done.returncode == 1 and "paths.root" in done.stderr
    assert not Path("/mlflow.db").exists() and not Path("/mlartifacts").exists()


@pytest.mark.slow
def test_missing_inputs_fail_before_the_mlflow_store_is_created(tmp_path):
    for app, args in (
        ("simulate", ["track=sprint"]),
        ("prepare", ["dataset=tiny"]),
        ("report", []),
        ("evaluate", ["model=iteration2"]),
        ("train", ["dataset=tiny"]),
    ):
        done = cli(app, f"paths.root={tmp_path}", *args, cwd=tmp_path)
        assert done.returncode == 1, (app, done.stderr[-2000:])
        assert "error:" in done.stderr and str(tmp_path) in done.stderr, (app, done.stderr[-500:])  # names the path
        assert not (tmp_path / "mlflow.db").exists(), app
        assert not (tmp_path / "mlartifacts").exists(), app


@pytest.mark.slow
def test_a_config_cannot_instantiate_targets_outside_the_whitelist(tmp_path):
    target = tmp_path / "pwned"
    done = cli(
        "train",
        f"paths.root={tmp_path}",
        "+hydra.callbacks.x._target_=pathlib.Path.touch",
        f"+hydra.callbacks.x.self={target}",
        cwd=tmp_path,
    )
    assert done.returncode == 1 and "error: Target 'pathlib.Path.touch' is not in the Hydra execution whitelist" in (
        done.stderr
    )
    assert "Traceback" not in done.stderr and len(done.stderr.strip().splitlines()) == 2, done.stderr
    assert not target.exists()


@pytest.mark.slow
def test_an_unknown_top_level_key_is_refused_naming_it(tmp_path):
    done = cli(
        "train", f"paths.root={tmp_path}", "+callbacks._target_=os.system", "+callbacks.command=touch x", cwd=tmp_path
    )
    assert done.returncode == 1, done.stderr[-2000:]
    assert done.stderr.splitlines()[0].startswith(
        "aerorom-train: error: unknown config key 'callbacks' at the top level"
    )
    assert "Traceback" not in done.stderr and not (tmp_path / "x").exists()


@pytest.mark.slow
def test_a_changed_search_space_on_resume_is_one_line(tmp_path):
    sweep = [
        "-m",
        f"paths.root={tmp_path}",
        f"paths.tracks_dir={TRACKS_DIR}",
        f"aero.table_csv={REPO / 'data' / 'processed' / 'wing' / 'all.csv'}",
        "tracking=none",
        "aero=physics",
        "track=circle",
        "hparams_search=controller_optuna",
        "hydra.sweeper.n_trials=1",
        f"hydra.sweep.dir={tmp_path}/sweep",
    ]
    first = cli("simulate", *sweep, cwd=tmp_path)
    assert first.returncode == 0, first.stderr[-2000:]
    done = cli("simulate", *sweep, "controller.w_drag=interval(1.0,50.0)", cwd=tmp_path)
    assert done.returncode == 1 and "Traceback" not in done.stderr
    errors = [line for line in done.stderr.splitlines() if "aerorom-simulate:" in line]
    assert len(errors) == 2 and "searched controller.w_drag over" in errors[0], done.stderr[-2000:]
    assert "hydra.sweeper.study_name=<new name>" in errors[0]


@pytest.mark.slow  # starts the app (a console-script process): outside the fast subset, as every test that does
@pytest.mark.parametrize(
    "app, override",
    [
        ("train", "paths.models_dir=/"),
        ("train", "paths.metrics_dir=/"),
        ("simulate", "publish.metrics_file=/x.json"),
        ("simulate", "publish.plots_dir=/"),
        ("simulate", "tracking.uri=sqlite:////aerorom-mlflow.db"),
        ("train", "tracking.artifact_root=/"),
        ("train", "hydra.run.dir=/"),
    ],
)
def test_no_output_lands_in_the_filesystem_root(tmp_path, app, override):
    before = sorted(os.listdir("/"))
    done = cli(app, f"paths.root={tmp_path}", override, cwd=tmp_path)
    key = override.split("=", 1)[0]
    assert done.returncode == 1, done.stderr[-2000:]
    assert f"error: {key}=" in done.stderr and "the filesystem root" in done.stderr, done.stderr[-2000:]
    assert "Traceback" not in done.stderr and len(done.stderr.strip().splitlines()) == 2, done.stderr
    assert sorted(os.listdir("/")) == before  # nothing written there: no model, metrics, timing/, store, .hydra
    assert not (tmp_path / "mlflow.db").exists()  # refused before the store was opened


@pytest.mark.slow  # starts the app
def test_a_sweep_dir_in_the_filesystem_root_is_refused(tmp_path):
    before = sorted(os.listdir("/"))  # what else put there is not this test's business: only what the app adds
    done = cli("train", "-m", f"paths.root={tmp_path}", "hydra.sweep.dir=/", "seed=1,2", cwd=tmp_path)
    assert done.returncode == 1 and "error: hydra.sweep.dir='/' is the filesystem root" in done.stderr
    assert sorted(os.listdir("/")) == before  # no job folder 0/, .hydra, multirun.yaml, parent-run file
    assert not (tmp_path / "mlflow.db").exists()


@pytest.mark.slow
def test_every_app_help_says_what_it_does_and_prints_no_warning(tmp_path):
    for app in ("data", "prepare", "train", "evaluate", "simulate", "compare", "report"):
        done = cli(app, "--help", cwd=tmp_path)
        assert done.returncode == 0, app
        assert done.stdout.startswith(f"aerorom-{app}: "), done.stdout[:200]
        assert "Main overrides" in done.stdout or app == "report", app
        assert "Warning" not in done.stderr and "warn" not in done.stderr.lower(), (app, done.stderr)


@pytest.mark.slow
def test_app_modules_import_no_heavy_library_before_their_run():
    """What makes ``--help`` and a config error answer in about a second: importing an app (as its console script
    does before Hydra parses the command line) loads neither torch, MLflow, matplotlib nor the numba kernels."""
    import subprocess
    import sys

    probe = (
        "import sys\n"
        "for app in ('data', 'prepare', 'train', 'evaluate', 'simulate', 'compare', 'reference', 'floor', 'report'):\n"
        "    __import__(f'aerorom.apps.{app}')\n"
        "from aerorom.rom.config import ModelConfig\n"
        "heavy = ('torch', 'mlflow', 'matplotlib', 'numba', 'aerorom.rom.pirom')\n"
        "print(' '.join(m for m in heavy if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, check=True)
    assert done.stdout.strip() == "", f"imported before run(): {done.stdout.strip()}"


@pytest.mark.slow
def test_a_root_that_is_a_file_is_refused_before_anything_is_written(tmp_path):
    (tmp_path / "docs").mkdir()
    root = tmp_path / "docs" / "notes.txt"
    root.write_text("not a project\n")
    done = cli("simulate", f"paths.root={root}", cwd=tmp_path)  # Hydra's own log folder goes to ./outputs
    assert done.returncode == 1 and "paths.root" in done.stderr
    assert [p.name for p in root.parent.iterdir()] == ["notes.txt"] and root.read_text() == "not a project\n"


@pytest.mark.slow
def test_bad_values_and_keys_fail_naming_them(make_cfg):
    with pytest.raises(ConfigError, match=r"model\.width must be >= 1, got -3"):
        validate(make_cfg("model.width=-3"), {"model": ModelConfig})
    with pytest.raises(ConfigError, match="epochs"):
        validate(make_cfg("model.epochs=many"), {"model": ModelConfig})
    with pytest.raises(ConfigCompositionException, match="model.colour"):
        make_cfg("model.colour=red")
    with pytest.raises(MissingConfigException, match="model/nope"):
        make_cfg("model=nope")
    with pytest.raises(MissingConfigException, match="experiment/iteration9"):
        make_cfg("experiment=iteration9")


@pytest.mark.slow
def test_a_real_app_stops_at_start_on_a_bad_override(tmp_path):
    done = cli("train", f"paths.root={tmp_path}", "tracking=none", "model.depth=99", cwd=tmp_path, timeout=120)
    assert done.returncode != 0
    assert "model.depth must be in [0, 8], got 99" in done.stderr
    assert not (tmp_path / "models").exists()  # nothing was trained or written


@pytest.mark.parametrize(
    "override,message",
    [
        ("controller.kind=bangbang", "controller.kind"),
        ("vehicle.mass_kg=-5", "vehicle.mass_kg"),
        ("sim.method=euler", "sim.method"),
        ("sim.control_period_s=2.0", "sim.control_period_s"),
    ],
)
@pytest.mark.slow
def test_bad_config_is_rejected_naming_the_key(make_cfg, tmp_path, override, message):
    cfg = make_cfg(*sim_overrides("aero=xfoil_table", override))
    with pytest.raises(ConfigError, match=message):
        simulate(cfg, str(tmp_path / "out"))


@pytest.mark.slow
def test_a_car_without_power_gets_an_error_not_a_lap_time(tmp_path):
    """The issue's command (the ODE solver's refusal: tests/simulation/test_robustness.py)."""
    done = cli(
        "simulate",
        f"paths.root={tmp_path}",
        f"paths.tracks_dir={TRACKS_DIR}",
        f"aero.table_csv={REPO / 'data' / 'processed' / 'wing' / 'all.csv'}",  # the committed plant table
        "tracking=none",
        "aero=physics",
        "track=circle",
        "sim.method=qss",
        "vehicle.power_w=0",
        f"hydra.run.dir={tmp_path}/run",
        cwd=tmp_path,
    )
    assert done.returncode == 1, done.stdout[-1000:]
    assert "error: the car stops at s=" in done.stderr and "not enough power" in done.stderr
    assert "Traceback" not in done.stderr and not done.stdout.strip()  # no metrics line
    assert not (tmp_path / "run" / "metrics.json").exists() and not (tmp_path / "metrics").exists()


# ------------------------------------------------------------------------------------------------ a full disk
@pytest.mark.slow
def test_a_full_model_folder_is_named_and_the_previous_model_and_metrics_survive(tmp_path):
    with small_disk(tmp_path / "disk", "2m") as disk:
        args = [
            f"paths.root={tmp_path}",
            f"paths.processed_dir={REPO / 'data' / 'processed'}",
            f"paths.models_dir={disk}/models",
            f"paths.metrics_dir={disk}/metrics",
            "tracking=none",
            "model.epochs=5",
            "model.width=8",
            f"hydra.run.dir={tmp_path}/run",
        ]
        first = cli("train", *args, cwd=tmp_path)
        assert first.returncode == 0, first.stderr[-2000:]
        model, metrics = disk / "models" / "iteration2", disk / "metrics" / "train" / "iteration2.json"
        saved = {p.name: p.read_bytes() for p in model.iterdir()}
        scores = read_metrics(metrics)
        filler = fill(disk)
        done = cli("train", *args, "seed=7", cwd=tmp_path)
        filler.unlink()
        assert done.returncode == 1, done.stderr[-2000:]
        errors = [line for line in done.stderr.splitlines() if line.startswith("aerorom-train:")]  # not the bar
        assert errors[0] == f"aerorom-train: error: no space left on device: {model}", done.stderr[-2000:]
        assert "Traceback" not in done.stderr and len(errors) == 2, done.stderr[-2000:]
        assert {p.name: p.read_bytes() for p in model.iterdir()} == saved  # the previous model, whole
        assert load_model(model).metrics["val_objective"] == pytest.approx(scores["val_objective"])  # digest checked
        assert read_metrics(metrics) == scores
        assert sorted(p.name for p in (disk / "models").iterdir()) == ["iteration2"]  # no staging folder left


@pytest.mark.slow
def test_a_full_disk_under_the_mlflow_store_is_named_and_the_store_survives(tmp_path, _empty_store_template):
    with small_disk(tmp_path / "disk", "8m") as disk:
        store = new_store_at(disk / "mlflow.db", _empty_store_template)
        args = [
            f"paths.root={tmp_path}",
            f"paths.tracks_dir={TRACKS_DIR}",
            f"aero.table_csv={REPO / 'data' / 'processed' / 'wing' / 'all.csv'}",
            "aero=physics",
            "track=circle",
            "sim.method=qss",
            f"tracking.uri=sqlite:///{store}",
        ]
        first = cli("simulate", *args, f"hydra.run.dir={tmp_path}/run1", cwd=tmp_path)
        assert first.returncode == 0, first.stderr[-2000:]
        lap = read_metrics(tmp_path / "run1" / "metrics.json")
        filler = fill(disk)
        done = cli("simulate", *args, f"hydra.run.dir={tmp_path}/run2", cwd=tmp_path)
        filler.unlink()
        assert done.returncode == 1, done.stderr[-3000:]
        errors = [line for line in done.stderr.splitlines() if line.startswith("aerorom-simulate:")]
        assert errors[0] == f"aerorom-simulate: error: no space left on device: {store}", done.stderr[-3000:]
        assert "Traceback" not in done.stderr and len(errors) == 2, done.stderr[-3000:]
        check_sqlite_store(store)  # the store still passes SQLite's check, its runs readable
        with closing(sqlite3.connect(store)) as con:
            runs = con.execute("SELECT run_uuid, status FROM runs").fetchall()
            (run_id,) = [r for r, status in runs if status == "FINISHED"]
            (logged,) = con.execute(
                "SELECT value FROM latest_metrics WHERE run_uuid = ? AND key = 'lap_time_s'", (run_id,)
            ).fetchone()
        assert logged == pytest.approx(lap["lap_time_s"])
        assert read_metrics(tmp_path / "run1" / "metrics.json") == lap


@pytest.mark.slow
def test_a_store_that_is_no_database_stops_the_app_in_one_line(tmp_path):
    notes = tmp_path / "notes.db"
    notes.write_text("not a database\n" * 100)
    done = cli(
        "simulate",
        f"paths.root={tmp_path}",
        f"paths.tracks_dir={TRACKS_DIR}",
        f"aero.table_csv={REPO / 'data' / 'processed' / 'wing' / 'all.csv'}",
        "aero=physics",
        "track=circle",
        "sim.method=qss",
        f"tracking.uri=sqlite:///{notes}",
        f"hydra.run.dir={tmp_path}/run",
        cwd=tmp_path,
    )
    assert done.returncode == 1 and "Traceback" not in done.stderr, done.stderr[-3000:]
    assert done.stderr.splitlines()[0] == (
        f"aerorom-simulate: error: MLflow store {notes} is not a SQLite database; restore it from a backup, or point "
        f"tracking.uri at another store"
    )
    assert notes.read_text() == "not a database\n" * 100 and not (tmp_path / "run" / "metrics.json").exists()
