"""`aerorom-simulate`: one lap with the wing controller in the loop; metrics JSON, trace and plots.

Returns the lap time, so `hparams_search=controller_optuna` (Hydra's Optuna sweeper) minimises it.
"""

from __future__ import annotations

import json

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from aerorom.apps import conf_dir
from aerorom.config import validate
from aerorom.simulation.experiment import SCHEMAS, build_setup, run_simulation
from aerorom.tracking import tracked_run


def simulate(cfg: DictConfig, out_dir: str) -> dict:
    groups = validate(cfg, SCHEMAS)
    with tracked_run(cfg, stage="simulate") as run:
        setup = build_setup(groups, cfg.paths.tracks_dir, cfg.paths.models_dir, cfg.model.name)
        outcome = run_simulation(setup, int(cfg.seed), out_dir)
        run.log_metrics({k: v for k, v in outcome.metrics.items() if isinstance(v, (int, float))})
        for path in outcome.files:
            run.log_artifact(path)
    return outcome.metrics


@hydra.main(version_base="1.3", config_path=conf_dir(), config_name="config")
def main(cfg: DictConfig) -> float:
    metrics = simulate(cfg, HydraConfig.get().runtime.output_dir)
    print(json.dumps(metrics, sort_keys=True))
    return float(metrics["lap_time_s"])


if __name__ == "__main__":
    main()
