"""The study report: every stage's metrics beside the source study's published figures.

- :mod:`.source_study`: the paper's Tables 1-4 and this project's targets (the one copy of those numbers);
- :mod:`.tables`: the metrics files read into :class:`StudyResults` and the comparison tables;
- :mod:`.figures`: the report's plots;
- :mod:`.stage_times`: the pipeline's stage wall times (chart, before/after, time targets);
- :mod:`.markdown`: ``reports/report.md``.
"""

from aerorom.workflow.report.markdown import ReportConfig, write_report
from aerorom.workflow.report.tables import StudyResults, metrics_mapping, summary_tables

__all__ = ["ReportConfig", "StudyResults", "metrics_mapping", "summary_tables", "write_report"]
