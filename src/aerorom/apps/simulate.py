"""aerorom-simulate: one lap with the wing controller in the loop (the ROM deciding, XFOIL's table the plant).

Writes metrics.json, trace.csv and plots (speed, wing settings, forces over distance; a two-wing car's lap also
active_aero.png: speed, front and rear flap, aero balance, the straight-mode zones) into the Hydra run folder and,
when publish.* is set (the DVC pipeline does), copies to those paths. Returns the lap time, so
hparams_search=controller_optuna minimises it.

Main overrides: experiment=fixed|drs|iteration1..4|s1223_*|aa2026_*  track=sprint|circle|circuit
  track.name=Spielberg  vehicle=default|f1|f1_2026  controller=fixed|drs|curvature|objective|predictive|two_mode
  aero=rom|xfoil_table|physics  sim.method=ode|qss  sim.wind.enabled=true
"""

from __future__ import annotations

import json
from pathlib import Path

from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from aerorom.apps import hydra_app
from aerorom.config import validate


def simulate(cfg: DictConfig, out_dir: str) -> dict:
    # the library is imported here, not at the top: ``--help`` and a config error answer in ~1 s, not ~8
    from aerorom.simulation.experiment import SCHEMAS, build_setup, run_simulation
    from aerorom.workflow.metrics_files import write_metrics
    from aerorom.workflow.report.study_runs import ExperimentInfo
    from aerorom.workflow.tracking.runs import tracked_run

    groups = validate(cfg, SCHEMAS)
    # inputs first (track file, plant table, ROM): a missing one fails before the MLflow store is touched
    setup = build_setup(groups, cfg.paths.tracks_dir, cfg.paths.models_dir, cfg.model.name)
    with tracked_run(cfg, stage="simulate") as tracker:
        outcome = run_simulation(setup, int(cfg.seed), out_dir)
        if setup.publish.metrics_file:  # the DVC metrics file, its timings beside it
            outcome.files += write_metrics(setup.publish.metrics_file, outcome.metrics)
            # what the experiment selected, beside its laps' metrics: the report's study runs are tagged with it
            outcome.files.append(ExperimentInfo.of(cfg).save(Path(setup.publish.metrics_file).parent))
        tracker.log_metrics({k: v for k, v in outcome.metrics.items() if isinstance(v, (int, float))})
        for path in outcome.files:
            tracker.log_artifact(path)
    return outcome.metrics


def run(cfg: DictConfig) -> float:
    metrics = simulate(cfg, HydraConfig.get().runtime.output_dir)
    print(json.dumps(metrics, sort_keys=True))
    return float(metrics["lap_time_s"])


main = hydra_app(run)

if __name__ == "__main__":
    main()
