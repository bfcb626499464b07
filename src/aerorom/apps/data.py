"""aerorom-data: run XFOIL for every polar of a dataset spec (conf/dataset/<name>.yaml).

Polars are written to <paths.raw_dir>/<dataset.name>/ exactly as XFOIL wrote them; a polar already there whose
XFOIL input is unchanged is kept. Prints the estimated cost first, then a progress bar.
Writes <paths.metrics_dir>/data/<dataset.name>.json (polars run/skipped/failed, XFOIL seconds per point).

Main overrides: dataset=paper|wing|section|naca4_family|tiny  dataset.overwrite=true  dataset.workers=2
"""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from aerorom.apps import hydra_app
from aerorom.config import validate


def run(cfg: DictConfig) -> dict:
    from aerorom.data.generate import generate
    from aerorom.data.spec import DatasetConfig, estimate_cost
    from aerorom.workflow.metrics_files import write_metrics
    from aerorom.workflow.tracking.runs import tracked_run

    spec = validate(cfg, {"dataset": DatasetConfig})["dataset"]
    raw_dir = Path(cfg.paths.raw_dir) / spec.name
    cost = estimate_cost(spec)
    print(
        f"dataset '{spec.name}': {cost['polars']} polars, {cost['points']} points; estimated XFOIL cost "
        f"{cost['cpu_s']:.0f} CPU-s, ~{cost['wall_s']:.0f} s wall on {cost['workers']} workers -> {raw_dir}"
    )
    with tracked_run(cfg, stage="data") as tracker:
        result = generate(spec, raw_dir)
        for _, err in result.failures:
            print(f"tolerated failure (dataset.max_failed_polars={spec.max_failed_polars}): {str(err).splitlines()[0]}")
        metrics = {**result.summary, "estimated_wall_s": cost["wall_s"]}
        write_metrics(Path(cfg.paths.metrics_dir) / "data" / f"{spec.name}.json", metrics)
        tracker.log_metrics(metrics)
    print(", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in metrics.items()))
    return metrics


main = hydra_app(run)

if __name__ == "__main__":
    main()
