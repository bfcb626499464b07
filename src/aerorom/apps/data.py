"""``aerorom-data``: run XFOIL for ``cfg.dataset`` into ``<paths.raw_dir>/<dataset.name>/``.

Polars whose raw file already exists (and matches the spec) are kept; ``dataset.overwrite=true`` recomputes them.
Writes ``<paths.metrics_dir>/data/<dataset.name>.json`` (polars run/skipped, XFOIL seconds per point).
"""

from __future__ import annotations

from pathlib import Path

import hydra
from omegaconf import DictConfig

from aerorom.apps import conf_dir
from aerorom.config import validate
from aerorom.dataset import DatasetConfig, estimate_cost, generate
from aerorom.io import write_json
from aerorom.tracking import tracked_run


@hydra.main(version_base="1.3", config_path=conf_dir(), config_name="config")
def main(cfg: DictConfig) -> dict:
    spec = validate(cfg, {"dataset": DatasetConfig})["dataset"]
    raw_dir = Path(cfg.paths.raw_dir) / spec.name
    cost = estimate_cost(spec)
    print(f"dataset '{spec.name}': {cost['polars']} polars, {cost['points']} points; estimated XFOIL cost "
          f"{cost['cpu_s']:.0f} CPU-s, ~{cost['wall_s']:.0f} s wall on {cost['workers']} workers -> {raw_dir}")
    with tracked_run(cfg, stage="data") as run:
        result = generate(spec, raw_dir)
        for job, err in result.failures:
            print(f"tolerated failure (dataset.max_failed_polars={spec.max_failed_polars}): {str(err).splitlines()[0]}")
        metrics = {**result.summary, "estimated_wall_s": cost["wall_s"]}
        write_json(Path(cfg.paths.metrics_dir) / "data" / f"{spec.name}.json", metrics)
        run.log_metrics(metrics)
    print(", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in metrics.items()))
    return metrics


if __name__ == "__main__":
    main()
