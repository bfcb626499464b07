"""``aerorom-prepare``: raw XFOIL polars -> ``<paths.processed_dir>/<dataset.name>/{all,train,val,test}.csv``.

Also writes ``cleaning_report.csv`` (per polar: dropped points and why, outliers), a polar plot
``<paths.reports_dir>/figures/prepare_<dataset.name>_polars.png`` and ``<paths.metrics_dir>/prepare/<name>.json``.
"""

from __future__ import annotations

from pathlib import Path

import hydra
from omegaconf import DictConfig

from aerorom.apps import conf_dir
from aerorom.config import validate
from aerorom.dataset import DatasetConfig, plot_polars, prepare
from aerorom.io import save_figure, write_json
from aerorom.tracking import tracked_run


@hydra.main(version_base="1.3", config_path=conf_dir(), config_name="config")
def main(cfg: DictConfig) -> dict:
    spec = validate(cfg, {"dataset": DatasetConfig})["dataset"]
    raw_dir = Path(cfg.paths.raw_dir) / spec.name
    processed_dir = Path(cfg.paths.processed_dir) / spec.name
    with tracked_run(cfg, stage="prepare") as run:
        result = prepare(spec, raw_dir, processed_dir, seed=int(cfg.seed))
        metrics = result.summary
        write_json(Path(cfg.paths.metrics_dir) / "prepare" / f"{spec.name}.json", metrics)
        figure = save_figure(Path(cfg.paths.reports_dir) / "figures" / f"prepare_{spec.name}_polars.png",
                             plot_polars(result.tables["all"]))
        run.log_metrics(metrics)
        run.log_artifact(processed_dir / "cleaning_report.csv", "data")
        run.log_artifact(figure, "figures")
    print(result.report.drop(columns=["file"]).to_string(index=False))
    print(", ".join(f"{k}={v}" for k, v in metrics.items()))
    return metrics


if __name__ == "__main__":
    main()
