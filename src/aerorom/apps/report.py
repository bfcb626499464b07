"""aerorom-report: every stage's metrics -> <paths.reports_dir>/report.md (+ figures, tables) and a terminal summary.

The last pipeline stage: it only reads what the other stages wrote (metrics/, reports/figures/), so it can be
re-run at any time; the main job runs it again at the end to print the summary tables.
"""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig
from rich.console import Console

from aerorom.apps import hydra_app
from aerorom.workflow.report import StudyResults, metrics_mapping, summary_tables, write_report
from aerorom.workflow.tracking.config import resolve_tracking_uri, tracking_config
from aerorom.workflow.tracking.runs import tracked_run


def run(cfg: DictConfig) -> str:
    metrics_dir, reports_dir = Path(cfg.paths.metrics_dir), Path(cfg.paths.reports_dir)
    figures_dir = reports_dir / "figures"
    # every stage figure except the lap plots of circuits (30 folders; they stay in reports/figures/simulate/)
    stage_figures = [
        p
        for p in sorted(figures_dir.rglob("*.png"))
        if not p.name.startswith("report_")
        and (p.parent.parent.parent != figures_dir / "simulate" or p.parent.name == "sprint")
    ]
    with tracked_run(cfg, stage="report") as tracker:
        report = write_report(metrics_dir, reports_dir, extra_figures=stage_figures)
        results = StudyResults.load(metrics_dir)
        tracker.log_metrics(metrics_mapping(results))
        tracker.log_artifact(report, "report")
        for folder in ("figures", "tables"):
            if (reports_dir / folder).is_dir():
                tracker.log_artifacts(reports_dir / folder, f"report/{folder}")
    console = Console()
    for table in summary_tables(results):
        console.print(table)
    console.print(f"report: {report.resolve()}")
    tcfg = tracking_config(cfg)
    if tcfg.enabled:
        uri = resolve_tracking_uri(tcfg.uri)
        console.print(f"MLflow store: {uri}  (open: mlflow ui --backend-store-uri {uri})")
    return str(report)


main = hydra_app(run)

if __name__ == "__main__":
    main()
