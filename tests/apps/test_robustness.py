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

from pathlib import Path

import pytest
from hydra.errors import ConfigCompositionException, MissingConfigException

from aerorom.apps.simulate import simulate
from aerorom.config import ConfigError, validate
from aerorom.rom.config import ModelConfig
from tests.helpers.processes import cli
from tests.helpers.sim import REPO, TRACKS_DIR, sim_overrides


def test_a_bad_config_value_is_one_line_and_exit_1(tmp_path):
    done = cli("train", f"paths.root={tmp_path}", "model.width=-3", cwd=tmp_path)
    assert done.returncode == 1
    assert "model.width must be >= 1, got -3" in done.stderr
    assert "Traceback" not in done.stderr and len(done.stderr.strip().splitlines()) == 2  # the error and the hint
    assert not (tmp_path / "mlflow.db").exists()


def test_the_full_traceback_is_there_on_request(tmp_path):
    done = cli("train", f"paths.root={tmp_path}", "model.width=-3", cwd=tmp_path, AEROROM_TRACEBACK="1")
    assert done.returncode == 1 and "Traceback" in done.stderr


@pytest.mark.parametrize("root", ["/", "/does/not/exist"])
def test_a_root_that_is_not_a_project_is_refused_before_anything_is_written(tmp_path, root):
    done = cli("simulate", f"paths.root={root}", cwd=tmp_path)
    assert done.returncode == 1 and "paths.root" in done.stderr
    assert not Path("/mlflow.db").exists() and not Path("/mlartifacts").exists()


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


def test_a_config_cannot_instantiate_targets_outside_the_whitelist(tmp_path):
    target = tmp_path / "pwned"
    done = cli(
        "train",
        f"paths.root={tmp_path}",
        "+hydra.callbacks.x._target_=pathlib.Path.touch",
        f"+hydra.callbacks.x.self={target}",
        cwd=tmp_path,
    )
    assert done.returncode != 0 and "not in the Hydra execution whitelist" in done.stderr
    assert not target.exists()


def test_every_app_help_says_what_it_does_and_prints_no_warning(tmp_path):
    for app in ("data", "prepare", "train", "evaluate", "simulate", "compare", "report"):
        done = cli(app, "--help", cwd=tmp_path)
        assert done.returncode == 0, app
        assert done.stdout.startswith(f"aerorom-{app}: "), done.stdout[:200]
        assert "Main overrides" in done.stdout or app == "report", app
        assert "Warning" not in done.stderr and "warn" not in done.stderr.lower(), (app, done.stderr)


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


def test_a_root_that_is_a_file_is_refused_before_anything_is_written(tmp_path):
    (tmp_path / "docs").mkdir()
    root = tmp_path / "docs" / "notes.txt"
    root.write_text("not a project\n")
    done = cli("simulate", f"paths.root={root}", cwd=tmp_path)  # Hydra's own log folder goes to ./outputs
    assert done.returncode == 1 and "paths.root" in done.stderr
    assert [p.name for p in root.parent.iterdir()] == ["notes.txt"] and root.read_text() == "not a project\n"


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
def test_bad_config_is_rejected_naming_the_key(make_cfg, tmp_path, override, message):
    cfg = make_cfg(*sim_overrides("aero=xfoil_table", override))
    with pytest.raises(ConfigError, match=message):
        simulate(cfg, str(tmp_path / "out"))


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
