"""aerorom-prepare: raw XFOIL polars -> cleaned, outlier-flagged, split tables.

Reads <paths.raw_dir>/<dataset.name>/*.pol and writes <paths.processed_dir>/<dataset.name>/{all,train,val,test}.csv,
cleaning_report.csv (per polar: dropped points and why, outliers), the polar plot
<paths.reports_dir>/figures/prepare_<dataset.name>_polars.png and <paths.metrics_dir>/prepare/<dataset.name>.json.

Main overrides: dataset=paper|wing|...  seed=42 (seeded validation hold-out)
"""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from aerorom.apps import hydra_app
from aerorom.config import validate


def run(cfg: DictConfig) -> dict:
    from aerorom.data.plots import plot_polars
    from aerorom.data.prepare import prepare, require_raw
    from aerorom.data.spec import DatasetConfig
    from aerorom.io import save_figure, write_json
    from aerorom.workflow.tracking.runs import tracked_run

    spec = validate(cfg, {"dataset": DatasetConfig})["dataset"]
    raw_dir = Path(cfg.paths.raw_dir) / spec.name
    processed_dir = Path(cfg.paths.processed_dir) / spec.name
    require_raw(spec, raw_dir)  # before the MLflow store is touched
    with tracked_run(cfg, stage="prepare") as tracker:
        result = prepare(spec, raw_dir, processed_dir, seed=int(cfg.seed))
        metrics = result.summary
        write_json(Path(cfg.paths.metrics_dir) / "prepare" / f"{spec.name}.json", metrics)
        figure = save_figure(
            Path(cfg.paths.reports_dir) / "figures" / f"prepare_{spec.name}_polars.png",
            plot_polars(result.tables["all"]),
        )
        tracker.log_metrics(metrics)
        tracker.log_artifact(processed_dir / "cleaning_report.csv", "data")
        tracker.log_artifact(figure, "figures")
    print(result.report.drop(columns=["file"]).to_string(index=False))
    print(", ".join(f"{k}={v}" for k, v in metrics.items()))
    return metrics


main = hydra_app(run)

if __name__ == "__main__":
    main()
