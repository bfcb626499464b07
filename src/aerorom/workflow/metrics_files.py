"""A stage's metrics files: what it measured about the model or the lap apart from how long things took.

Accuracy and lap results are the same on any machine (within float tolerance), so they are DVC metrics and
``dvc metrics diff`` shows only real changes. Timings (query latency, speedups, controller step times, XFOIL
seconds) depend on the machine and its load: they go to a sibling ``timing/`` folder
(``metrics/evaluate/iteration2.json`` -> ``metrics/evaluate/timing/iteration2.json``), which DVC tracks as a
plain output. MLflow logs both. :func:`read_metrics` gives them back merged.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from aerorom.io import write_json

TIMING_FOLDER = "timing"
_TIMING_SUFFIXES = ("_us", "_ms", "_us_median", "_us_per_query", "_ms_max", "_query_ms", "_point_ms", "wall_s")
_TIMING_PREFIXES = ("speedup", "xfoil_seconds", "xfoil_solve_seconds", "neuralfoil_query", "neuralfoil_batch")


class MetricsFileError(ValueError):
    """A metrics file is unreadable or malformed; the message names the file (and line)."""


def is_timing(key: str) -> bool:
    """Whether a metric is a wall-clock measurement (machine-dependent) rather than a result."""
    return key.startswith(_TIMING_PREFIXES) or key.endswith(_TIMING_SUFFIXES)


def timing_path(path: str | os.PathLike) -> Path:
    path = Path(path)
    return path.parent / TIMING_FOLDER / path.name


def write_metrics(path: str | os.PathLike, metrics: Mapping[str, Any]) -> list[Path]:
    """Write the results to ``path`` and the timings beside it (each atomically); returns the files written."""
    results = {k: v for k, v in metrics.items() if not is_timing(k)}
    timings = {k: v for k, v in metrics.items() if is_timing(k)}
    written = [write_json(path, results)]
    if timings:
        written.append(write_json(timing_path(path), timings))
    return written


def _read_one(path: Path) -> dict[str, float]:
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise MetricsFileError(f"{path}:{exc.lineno}: malformed metrics JSON: {exc.msg}") from None
    if not isinstance(data, dict):
        raise MetricsFileError(f"{path}:1: metrics file must hold a JSON object, got {type(data).__name__}")
    return {k: float(v) for k, v in data.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}


def read_metrics(path: str | os.PathLike) -> dict[str, float]:
    """One stage's flat metrics with its timings merged in; non-numeric entries are dropped."""
    path = Path(path)
    out = _read_one(path)
    if timing_path(path).is_file():
        out.update(_read_one(timing_path(path)))
    return out
