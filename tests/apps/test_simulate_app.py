"""`aerorom-simulate` through real Hydra (compose API and the console script), real MLflow SQLite.

Bad keys and values, a car without power: tests/apps/test_robustness.py."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from aerorom.apps.simulate import simulate
from aerorom.config import ConfigError
from aerorom.simulation import METRIC_KEYS
from aerorom.workflow.metrics_files import read_metrics
from aerorom.workflow.report.study_runs import ExperimentInfo
from tests.helpers.sim import REPO, rom_dir, sim_overrides


@pytest.mark.slow
def test_simulate_writes_metrics_trace_and_plots(make_cfg, tmp_path):
    cfg = make_cfg(*sim_overrides("aero=xfoil_table", "controller=objective", "track=sprint"))
    out = tmp_path / "out"
    metrics = simulate(cfg, str(out))
    assert set(METRIC_KEYS) <= set(metrics)
    assert json.loads((out / "metrics.json").read_text()) == pytest.approx(metrics)
    assert (out / "trace.csv").read_text().startswith("s,t,")
    for name in ("speed.png", "wing.png", "forces.png"):
        assert (out / name).stat().st_size > 10_000
    assert metrics["lap_time_fixed_s"] > 0 and "lap_time_gain_vs_fixed_s" in metrics


@pytest.mark.slow
def test_rom_decides_on_a_real_circuit_with_the_f1_car(make_cfg, tmp_path):
    cfg = make_cfg(
        *sim_overrides(
            "aero=rom",
            f"aero.model_dir={rom_dir()}",
            "track=circuit",
            "track.name=Spielberg",
            "vehicle=f1",
            "controller=predictive",
            "sim.compare_fixed=false",
        )
    )
    metrics = simulate(cfg, str(tmp_path / "out"))
    assert 55 < metrics["lap_time_s"] < 75  # an F1 lap of the Red Bull Ring is ~63-66 s
    assert 0.0 < metrics["rom_out_of_envelope_frac"] < 0.6  # fast straights exceed the ROM's Re range
    assert metrics["controller_step_p99_ms"] > 0


@pytest.mark.slow
def test_the_s1223_wing_laps_with_its_flap_and_refuses_a_camber_decider(make_cfg, tmp_path):
    """wing=s1223 through the real configs: the section's table is the plant, the trace logs the flap; a NACA
    model deciding for it fails in one line before the lap (and its MLflow run) starts."""
    from tests.helpers.sim import SECTION_CSV, TRACKS_DIR

    common = [f"aero.table_csv={SECTION_CSV}", f"paths.tracks_dir={TRACKS_DIR}", "sim.method=qss"]
    cfg = make_cfg("experiment=s1223_drs", *common, "sim.compare_fixed=false")
    out = tmp_path / "out"
    metrics = simulate(cfg, str(out))
    trace = (out / "trace.csv").read_text().splitlines()
    assert "flap_deg" in trace[0].split(",") and "camber" not in trace[0].split(",")
    assert 10 < metrics["lap_time_s"] < 30 and metrics["controller_steps"] > 0
    bad = make_cfg("wing=s1223", "aero=rom", f"aero.model_dir={rom_dir()}", *common)
    with pytest.raises(ValueError, match=r"sets the wing by flap_deg but the decider \(rom\) by camber"):
        simulate(bad, str(tmp_path / "bad"))


@pytest.mark.slow
def test_console_script_prints_one_json_line_and_copies_metrics(tmp_path, empty_store):
    metrics_file = tmp_path / "metrics" / "simulate" / "sprint.json"
    cmd = [
        str(Path(sys.executable).parent / "aerorom-simulate"),
        f"paths.root={tmp_path}",
        "tracking=mlflow",
        *sim_overrides(
            "aero=physics",
            "controller=curvature",
            f"publish.metrics_file={metrics_file}",
            f"hydra.run.dir={tmp_path / 'run'}",
        ),
    ]
    proc = _run_console_script(cmd, tmp_path)
    last = proc.stdout.strip().splitlines()[-1]
    printed = json.loads(last)
    assert read_metrics(metrics_file) == pytest.approx(printed)
    assert (tmp_path / "run" / "metrics.json").exists()
    # what the experiment selected, beside the published metrics (the report tags its study runs with it)
    assert ExperimentInfo.load(metrics_file.parent) == ExperimentInfo("none", "iteration2", "curvature", False)
    # the run is in the real MLflow SQLite store with its metrics
    from mlflow.tracking import MlflowClient

    client = MlflowClient(tracking_uri=f"sqlite:///{tmp_path}/mlflow.db")
    runs = [r for e in client.search_experiments() for r in client.search_runs([e.experiment_id])]
    assert any(r.data.metrics.get("lap_time_s") == pytest.approx(printed["lap_time_s"]) for r in runs)


def test_csv_track_needs_a_path(make_cfg, tmp_path):
    cfg = make_cfg(*sim_overrides("aero=xfoil_table", "track=csv"))
    with pytest.raises(ConfigError, match="track"):
        simulate(cfg, str(tmp_path / "out"))


@pytest.mark.slow
def test_csv_track_by_path_and_circle_by_radius(make_cfg, tmp_path):
    path = Path(REPO, "..", "shared", "tracks", "centerlines", "Norisring.csv").resolve()
    cfg = make_cfg(
        *sim_overrides("aero=xfoil_table", "track=csv", f"track.path={path}", "controller=fixed", "vehicle=f1")
    )
    norisring = simulate(cfg, str(tmp_path / "a"))
    cfg = make_cfg(*sim_overrides("aero=xfoil_table", "track=circle", "track.radius_m=50", "controller=fixed"))
    circle = simulate(cfg, str(tmp_path / "b"))
    assert norisring["lap_time_s"] > 40 and circle["v_max_kmh"] == pytest.approx(circle["v_min_kmh"], rel=1e-3)


@pytest.mark.slow
def test_wind_trials_differ_and_are_averaged(make_cfg, tmp_path):
    cfg = make_cfg(
        *sim_overrides(
            "aero=xfoil_table",
            "controller=drs",
            "sim.wind.enabled=true",
            "sim.trials=3",
            "sim.wind.speed_mps=5",
            "sim.compare_fixed=false",
        )
    )
    metrics = simulate(cfg, str(tmp_path / "out"))
    assert metrics["trials"] == 3 and metrics["lap_time_s_std"] > 0
    again = simulate(cfg, str(tmp_path / "again"))
    timing = ("controller_step_mean_ms", "controller_step_p99_ms")
    assert {k: v for k, v in again.items() if k not in timing} == {k: v for k, v in metrics.items() if k not in timing}


@pytest.mark.slow
def test_a_multirun_over_circuits_gives_each_lap_its_files_and_its_mlflow_run(tmp_path, empty_store):
    """The pipeline's form (dvc.yaml, stage simulate): one process drives an experiment's circuits, a Hydra multirun
    over track.name; each lap publishes its own metrics, trace and plots under its track's name (the ${track.name}
    in the paths) and is its own MLflow run, a child of the sweep's."""
    circuits = ["Spielberg", "Budapest"]
    cmd = [
        str(Path(sys.executable).parent / "aerorom-simulate"),
        "--multirun",
        f"paths.root={tmp_path}",
        "tracking=mlflow",
        *sim_overrides(
            "aero=xfoil_table",
            "controller=fixed",
            "track=circuit",
            f"track.name={','.join(circuits)}",
            "vehicle=f1",
            "sim.compare_fixed=false",
            f"publish.metrics_file={tmp_path}/metrics/${{track.name}}.json",
            f"publish.trace_file={tmp_path}/traces/${{track.name}}.csv",
            f"publish.plots_dir={tmp_path}/figures/${{track.name}}",
            f"hydra.sweep.dir={tmp_path / 'sweep'}",
        ),
    ]
    proc = _run_console_script(cmd, tmp_path)
    printed = [json.loads(line) for line in proc.stdout.splitlines() if line.startswith("{")]
    times = {name: read_metrics(tmp_path / "metrics" / f"{name}.json")["lap_time_s"] for name in circuits}
    assert sorted(times.values()) == sorted(p["lap_time_s"] for p in printed) and len(set(times.values())) == 2
    for job, name in enumerate(circuits):
        assert (tmp_path / "traces" / f"{name}.csv").read_bytes() == (
            tmp_path / "sweep" / str(job) / "trace.csv"
        ).read_bytes()
        for plot in ("speed.png", "wing.png", "forces.png"):
            published = (tmp_path / "figures" / name / plot).read_bytes()
            assert published == (tmp_path / "sweep" / str(job) / plot).read_bytes() and len(published) > 10_000
    from mlflow.tracking import MlflowClient

    client = MlflowClient(tracking_uri=f"sqlite:///{tmp_path}/mlflow.db")
    runs = [r for e in client.search_experiments() for r in client.search_runs([e.experiment_id])]
    laps = [r for r in runs if "lap_time_s" in r.data.metrics]
    assert sorted(r.data.metrics["lap_time_s"] for r in laps) == pytest.approx(sorted(times.values()))
    parents = {r.data.tags.get("mlflow.parentRunId") for r in laps}
    assert len(parents) == 1 and None not in parents and all(r.info.status == "FINISHED" for r in laps)


def _run_console_script(cmd: list[str], cwd: Path) -> subprocess.CompletedProcess:
    """Run ``cmd`` on this checkout's package and configs (a relative PYTHONPATH would not survive ``cwd``);
    fails the test if it exits non-zero."""
    env = {**os.environ, "AEROROM_CONF": str(REPO / "conf"), "PYTHONPATH": str(REPO / "src")}
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=cwd, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc
