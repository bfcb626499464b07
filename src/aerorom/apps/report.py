"""aerorom-report: every stage's metrics -> <paths.reports_dir>/report.md (+ figures, tables) and a terminal summary.

The last pipeline stage: it only reads what the other stages wrote (metrics/, reports/figures/), so it can be
re-run at any time; the main job runs it again at the end to print the summary tables. With a stage-time CSV of a
pipeline run (`aerorom-repro`, reports/pipeline_times.csv) it draws each stage's wall time, and beside an earlier one
(reports/pipeline_times_before.csv) compares them and the totals with the pipeline's time targets.

Main overrides: report.stage_times=reports/pipeline_times.csv  report.stage_times_before=old_times.csv
"""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from aerorom.apps import hydra_app
from aerorom.config import validate


def run(cfg: DictConfig) -> str:
    metrics_dir, reports_dir = Path(cfg.paths.metrics_dir), Path(cfg.paths.reports_dir)
    figures_dir = reports_dir / "figures"
    if not metrics_dir.is_dir():  # before the MLflow store is touched
        raise FileNotFoundError(f"no metrics in {metrics_dir}: run the pipeline's stages first (dvc repro)")
    from rich.console import Console

    from aerorom.workflow.report import ReportConfig, StudyResults, metrics_mapping, summary_tables, write_report
    from aerorom.workflow.report.markdown import stage_time_files
    from aerorom.workflow.report.study_runs import ExperimentInfo, compare_url, log_study, study_summary
    from aerorom.workflow.tracking.config import tracking_config
    from aerorom.workflow.tracking.provenance import git_commit
    from aerorom.workflow.tracking.runs import client_for, tracked_run

    # every stage figure except the lap plots of circuits (30 folders; they stay in reports/figures/simulate/)
    stage_figures = [
        p
        for p in sorted(figures_dir.rglob("*.png"))
        if not p.name.startswith("report_")
        and (p.parent.parent.parent != figures_dir / "simulate" or p.parent.name == "sprint")
    ]
    opts = validate(cfg, {"report": ReportConfig})["report"]
    stage_time_files(reports_dir, opts.stage_times, opts.stage_times_before)  # a file given but missing: now
    with tracked_run(cfg, stage="report") as tracker:
        report = write_report(
            metrics_dir,
            reports_dir,
            extra_figures=stage_figures,
            stage_times=opts.stage_times,
            stage_times_before=opts.stage_times_before,
        )
        results = StudyResults.load(metrics_dir)
        tracker.log_metrics(metrics_mapping(results))
        tcfg = tracking_config(cfg)
        if tcfg.enabled:
            selections = {e: ExperimentInfo.load(metrics_dir / "simulate" / e) for e in results.experiments}
            log_study(results, {e: info for e, info in selections.items() if info}, tcfg, git_commit())
        tracker.log_artifact(report, "report")
        for folder in ("figures", "tables"):
            if (reports_dir / folder).is_dir():
                tracker.log_artifact(reports_dir / folder, f"report/{folder}")
    console = Console()
    for table in summary_tables(results):
        console.print(table)
    console.print(f"report: {report.resolve()}")
    if tcfg.enabled:
        client, uri = client_for(tcfg)
        console.print(f"MLflow store: {uri}  (open: mlflow ui --backend-store-uri {uri})")
        summary = study_summary(client, tcfg)
        if summary and summary[1]:
            console.print("iterations side by side: " + compare_url("http://127.0.0.1:5000", *summary))
    return str(report)


main = hydra_app(run)

if __name__ == "__main__":
    main()
