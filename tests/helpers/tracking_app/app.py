"""A small real Hydra app for the workflow tests: exercises aerorom.tracking the way the stage apps do.

It evaluates a quadratic bowl at (x, y, log10 lr) from its config, logs it as a metric plus a figure and an artifact,
writes a metrics file, and returns the value (so the Optuna sweeper can minimise it).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import hydra
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from omegaconf import DictConfig

from aerorom import io
from aerorom.apps import EXECUTION_WHITELIST
from aerorom.workflow.tracking.runs import tracked_run


@hydra.main(
    config_path=str(Path(__file__).resolve().parent), config_name="app", execution_whitelist=EXECUTION_WHITELIST
)
def main(cfg: DictConfig) -> float:
    time.sleep(cfg.toy.sleep_s)
    value = (cfg.toy.x - 1.0) ** 2 + (cfg.toy.y + 2.0) ** 2 + (math.log10(cfg.model.lr) + 2.5) ** 2
    out = Path(cfg.paths.metrics_dir) / "toy" / f"{cfg.toy.x}_{cfg.toy.y}.json"
    with tracked_run(cfg, stage="toy") as run:
        if cfg.toy.fail_at_x is not None and cfg.toy.x == cfg.toy.fail_at_x:
            raise RuntimeError(f"toy job asked to fail at x={cfg.toy.x}")
        run.log_metrics({"objective": value, "x": cfg.toy.x})
        fig, ax = plt.subplots()
        ax.plot([cfg.toy.x], [cfg.toy.y], "o")
        run.log_figure(fig, "figures/point.png")
        plt.close(fig)
        io.write_json(out, {"objective": value})
        run.log_artifact(out, "metrics")
        run.set_tags({"toy": "yes"})
        time.sleep(float(cfg.toy.get("hold_s", 0.0)))  # inside the run: lets the kill tests stop it there
    return value


if __name__ == "__main__":
    main()
