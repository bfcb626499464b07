"""``aerorom-report``: metrics files -> ``<paths.reports_dir>/report.md`` (+ figures, tables) and a terminal summary.

The last pipeline stage: it only reads what the other stages wrote, so it can be re-run at any time.
"""

from __future__ import annotations

from pathlib import Path

import hydra
from omegaconf import DictConfig
from rich.console import Console

from aerorom.apps import conf_dir
from aerorom.report import StudyResults, metrics_mapping, summary_tables, write_report
from aerorom.tracking import resolve_tracking_uri, tracked_run, tracking_config


@hydra.main(version_base="1.3", config_path=conf_dir(), config_name="config")
def main(cfg: DictConfig) -> str:
    metrics_dir, reports_dir = Path(cfg.paths.metrics_dir), Path(cfg.paths.reports_dir)
    figures_dir = reports_dir / "figures"
    # every stage figure except the lap plots of circuits (30 folders; they stay in reports/figures/simulate/)
    stage_figures = [p for p in sorted(figures_dir.rglob("*.png")) if not p.name.startswith("report_")
                     and (p.parent.parent.parent != figures_dir / "simulate" or p.parent.name == "sprint")]
    with tracked_run(cfg, stage="report") as run:
        report = write_report(metrics_dir, reports_dir, extra_figures=stage_figures)
        results = StudyResults.load(metrics_dir)
        run.log_metrics(metrics_mapping(results))
        run.log_artifact(report, "report")
        for folder in ("figures", "tables"):
            if (reports_dir / folder).is_dir():
                run.log_artifacts(reports_dir / folder, f"report/{folder}")
    console = Console()
    for table in summary_tables(results):
        console.print(table)
    console.print(f"report: {report.resolve()}")
    tcfg = tracking_config(cfg)
    if tcfg.enabled:
        uri = resolve_tracking_uri(tcfg.uri)
        console.print(f"MLflow store: {uri}  (open: mlflow ui --backend-store-uri {uri})")
    return str(report)


if __name__ == "__main__":
    main()
