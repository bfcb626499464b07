"""From validated configs to a finished simulation: build everything, run trials (and the fixed baseline), write
metrics.json, trace.csv and plots. The `aerorom-simulate` app is a thin wrapper around `run_simulation`."""

from __future__ import annotations

import dataclasses
import shutil
from dataclasses import dataclass, field
from pathlib import Path

from tqdm.auto import tqdm

from aerorom.io import atomic_path, write_csv, write_json
from aerorom.simulation.aero import AeroConfig, AeroModel, build_aero, build_plant_aero, check_same_shape
from aerorom.simulation.control import ControllerConfig, OracleSpec, WingController, build_controller
from aerorom.simulation.lap import LapResult, SimConfig, mean_metrics, simulate_lap
from aerorom.simulation.plots import plot_lap
from aerorom.simulation.track import Track, TrackConfig, build_track
from aerorom.simulation.vehicle import Vehicle, VehicleConfig, build_vehicle


@dataclass
class PublishConfig:
    """Schema of the ``publish`` node: extra copies of a lap's outputs at fixed paths (the DVC pipeline sets them;
    an ad-hoc run writes only into its own Hydra run directory, so it never overwrites the pipeline's files)."""

    metrics_file: str | None = None  # metrics JSON (DVC metrics)
    trace_file: str | None = None  # trace.csv (DVC plots)
    plots_dir: str | None = None  # speed/wing/forces plots


SCHEMAS = {
    "track": TrackConfig,
    "vehicle": VehicleConfig,
    "controller": ControllerConfig,
    "aero": AeroConfig,
    "sim": SimConfig,
    "publish": PublishConfig,
}


@dataclass
class Setup:
    track: Track
    vehicle: Vehicle
    controller: WingController | OracleSpec
    plant: AeroModel
    aero: AeroModel
    sim: SimConfig
    controller_cfg: ControllerConfig
    publish: PublishConfig = field(default_factory=PublishConfig)


@dataclass
class Outcome:
    metrics: dict
    result: LapResult  # first trial (trace and plots)
    baseline: LapResult | None  # fixed wing, same conditions
    files: list[Path]


def build_setup(
    groups: dict, tracks_dir: str | Path, models_dir: str | Path | None = None, model_name: str | None = None
) -> Setup:
    """Everything a lap needs, from the validated config groups (see SCHEMAS); a ValueError in one line if the plant
    and the decider are not the same kind of section (camber against flap)."""
    aero_cfg: AeroConfig = groups["aero"]
    plant = build_plant_aero(aero_cfg)
    vehicle = build_vehicle(groups["vehicle"], plant)
    aero = build_aero(aero_cfg, models_dir, model_name, plant=plant)
    check_same_shape(plant, aero)  # before any lap (and before the app opens its MLflow run)
    track = build_track(groups["track"], tracks_dir)
    controller = build_controller(groups["controller"], aero, vehicle, track)
    return Setup(
        track,
        vehicle,
        controller,
        plant,
        aero,
        groups["sim"],
        groups["controller"],
        groups.get("publish") or PublishConfig(),
    )


def _laps(setup: Setup, controller: WingController | OracleSpec, seed: int, progress: bool) -> list[LapResult]:
    sim = setup.sim
    trials = sim.trials if sim.wind.enabled else 1
    results = []
    for trial in range(trials):
        label = f"{controller.cfg.kind} lap" + (f" {trial + 1}/{trials}" if trials > 1 else "")
        with tqdm(total=round(setup.track.length), unit="m", desc=label, disable=not progress) as bar:

            def advance(s: float) -> None:
                bar.update(max(round(s) - bar.n, 0))

            results.append(
                simulate_lap(
                    setup.track, setup.vehicle, controller, setup.plant, sim, seed=seed, trial=trial, progress=advance
                )
            )
            advance(setup.track.length)
    return results


def run_simulation(setup: Setup, seed: int, out_dir: str | Path, progress: bool = True) -> Outcome:
    """Run the configured controller (and the fixed baseline), write metrics.json, trace.csv, plots into out_dir
    and to publish.trace_file / plots_dir if set (the app writes publish.metrics_file: results apart from timings)."""
    sim = setup.sim
    results = _laps(setup, setup.controller, seed, progress)
    metrics = mean_metrics(results)
    baseline = None
    if sim.compare_fixed:
        if setup.controller_cfg.kind == "fixed":
            baseline_results = results
        else:
            fixed_cfg = dataclasses.replace(setup.controller_cfg, kind="fixed")
            fixed = build_controller(fixed_cfg, setup.aero, setup.vehicle, setup.track)
            baseline_results = _laps(setup, fixed, seed, progress)
        base = mean_metrics(baseline_results)
        baseline = baseline_results[0]
        metrics["lap_time_fixed_s"] = base["lap_time_s"]
        metrics["lap_time_gain_vs_fixed_s"] = base["lap_time_s"] - metrics["lap_time_s"]
        metrics["energy_drag_saved_vs_fixed_kj"] = base["energy_drag_kj"] - metrics["energy_drag_kj"]
    out_dir = Path(out_dir)
    trace = write_csv(out_dir / "trace.csv", results[0].trace)
    plots = plot_lap(results[0], baseline if setup.controller_cfg.kind != "fixed" else None, out_dir)
    files = [write_json(out_dir / "metrics.json", metrics), trace, *plots]
    publish = setup.publish
    # the published trace and plots are copies of the run folder's (drawing them again cost as much as a lap)
    if publish.trace_file:
        files.append(_copy(trace, publish.trace_file))
    if publish.plots_dir:
        files += [_copy(path, Path(publish.plots_dir) / path.name) for path in plots]
    return Outcome(metrics, results[0], baseline, files)


def _copy(source: Path, target: str | Path) -> Path:
    """Copy a written file to target atomically (a reader never sees half of it); returns target."""
    with atomic_path(target) as tmp:
        shutil.copyfile(source, tmp)
    return Path(target)
