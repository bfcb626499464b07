"""Hostile but fair use of the apps, through their real console scripts: every bad input stops the app with one
clear line naming it, a non-zero exit, and nothing written where it should not be."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

BIN = Path(sys.executable).parent


def cli(app: str, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("MLFLOW_TRACKING_URI", "AEROROM_TRACEBACK")}
    env["MPLBACKEND"] = "Agg"
    return subprocess.run(
        [str(BIN / f"aerorom-{app}"), *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=300
    )


def test_a_bad_config_value_is_one_line_and_exit_1(tmp_path):
    done = cli("train", f"paths.root={tmp_path}", "model.width=-3", cwd=tmp_path)
    assert done.returncode == 1
    assert "model.width must be >= 1, got -3" in done.stderr
    assert "Traceback" not in done.stderr and len(done.stderr.strip().splitlines()) == 2  # the error and the hint
    assert not (tmp_path / "mlflow.db").exists()


def test_the_full_traceback_is_there_on_request(tmp_path):
    env_done = subprocess.run(
        [str(BIN / "aerorom-train"), f"paths.root={tmp_path}", "model.width=-3"],
        cwd=tmp_path,
        env={**os.environ, "AEROROM_TRACEBACK": "1"},
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert env_done.returncode == 1 and "Traceback" in env_done.stderr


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
