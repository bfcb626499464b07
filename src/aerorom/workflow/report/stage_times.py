"""The pipeline's own cost in the report: each stage's wall time of a pipeline run (recorded by
:mod:`aerorom.workflow.repro`), as a chart, and beside an earlier run's against the time targets. A group's time
is its wall time: with stages side by side, the union of their intervals (``repro.wall_seconds``)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from aerorom.workflow.report.source_study import PIPELINE_TIME_TARGETS
from aerorom.workflow.repro import wall_seconds

ABSENT = "absent"  # the status of a stage one of the two timing files does not have
_COLOURS = {"ran": "C0", "failed": "C3", "unchanged": "0.6"}


def in_group(stage: str, prefixes: tuple[str, ...]) -> bool:
    return any(stage == p or stage.startswith(p) for p in prefixes)


def figure_stage_times(after: pd.DataFrame, before: pd.DataFrame | None = None):
    """Horizontal bars, slowest stage on top: every stage's wall time (s), coloured by status (ran, unchanged =
    skipped by DVC at 0 s, failed); with an earlier run, its times as grey outlines behind (and its stages the later
    run does not have, marked absent, at the bottom). The total is in the title."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    frame = after.sort_values("seconds", ascending=False, kind="stable").reset_index(drop=True)
    if before is not None:
        gone = before[~before["stage"].isin(set(frame["stage"]))]
        frame = pd.concat([frame, gone.assign(seconds=math.nan, status=ABSENT)], ignore_index=True)
    y = np.arange(len(frame))
    fig, ax = plt.subplots(figsize=(9, 1.2 + 0.2 * max(len(frame), 1)))
    right = max(float(np.nan_to_num(frame["seconds"]).max()) if len(frame) else 0.0, 1.0)
    handles = []
    if before is not None:
        earlier = np.nan_to_num(before.set_index("stage")["seconds"].reindex(frame["stage"]).to_numpy(float))
        ax.barh(y, earlier, height=0.8, color="none", edgecolor="0.45", lw=0.8)
        handles.append(Patch(facecolor="none", edgecolor="0.45", label="before"))
        right = max(right, float(earlier.max()) if len(earlier) else 0.0)
    ax.barh(y, np.nan_to_num(frame["seconds"]), height=0.55, color=[_COLOURS.get(s, "C1") for s in frame["status"]])
    for yi, (seconds, status) in enumerate(zip(frame["seconds"], frame["status"])):
        if status in ("unchanged", ABSENT):
            label, x = status, 0.0
        else:
            label, x = f"{seconds:.0f} s" + (" FAILED" if status == "failed" else ""), seconds
        ax.text(x + 0.005 * right, yi, label, va="center", fontsize=6)
    ax.set_yticks(y, frame["stage"], fontsize=6)
    ax.set_ylim(len(frame) - 0.5, -0.5)  # slowest on top
    ax.set_xlim(0, 1.12 * right)
    ax.set_xlabel("wall time (s)")
    ran = after[after["status"] != "unchanged"]
    ax.set_title(
        f"pipeline: {wall_seconds(after):.0f} s wall, {float(after['seconds'].sum()):.0f} s summed over stages "
        f"({len(ran)} ran, {len(after) - len(ran)} unchanged)"
        + (f"; before: {wall_seconds(before):.0f} s wall" if before is not None else ""),
        fontsize=9,
    )
    handles += [Patch(color=c, label=s) for s, c in _COLOURS.items() if s in set(frame["status"])]
    ax.legend(handles=handles, fontsize=7, loc="lower right")
    fig.tight_layout()
    return fig


def before_after_table(before: pd.DataFrame, after: pd.DataFrame) -> pd.DataFrame:
    """One row per stage of either file (the later run's order, slowest first, then stages only the earlier run
    had): both wall times (s), the change (s), both statuses; a stage missing from a file has NaN s and status
    ``absent``."""
    old, new = before.set_index("stage"), after.sort_values("seconds", ascending=False, kind="stable")
    stages = list(new["stage"]) + [s for s in before["stage"] if s not in set(new["stage"])]
    new = new.set_index("stage")
    frame = pd.DataFrame(
        {
            "stage": stages,
            "before s": old["seconds"].reindex(stages).to_numpy(float),
            "after s": new["seconds"].reindex(stages).to_numpy(float),
            "before status": old["status"].reindex(stages).fillna(ABSENT).to_numpy(),
            "after status": new["status"].reindex(stages).fillna(ABSENT).to_numpy(),
        }
    )
    frame.insert(3, "change s", frame["after s"] - frame["before s"])
    return frame


def _group_total(frame: pd.DataFrame | None, prefixes: tuple[str, ...]) -> tuple[float, int, int]:
    """(wall time s, stages that ran, stages) of the group in one timing file."""
    if frame is None:
        return math.nan, 0, 0
    mine = frame[[in_group(s, prefixes) for s in frame["stage"]]]
    return wall_seconds(mine), int((mine["status"] != "unchanged").sum()), len(mine)


def time_target_table(after: pd.DataFrame, before: pd.DataFrame | None = None) -> pd.DataFrame:
    """Each time target with the group's total wall time (s) before and after, whether the later total meets it,
    and how many of the group's stages ran in each (a stage DVC skipped counts 0 s: a fresh clone's ``dvc repro``
    skips the XFOIL stages, but a skipped training or lap stage makes its total no measurement of the target)."""
    rows: list[dict[str, Any]] = []
    for label, (prefixes, bound) in PIPELINE_TIME_TARGETS.items():
        seconds, ran, total = _group_total(after, prefixes)
        row: dict[str, Any] = {"stages": label}
        if before is not None:
            old, old_ran, old_total = _group_total(before, prefixes)
            row["before s"], row["ran before"] = old, f"{old_ran} of {old_total}"
        row["after s"], row["ran after"] = seconds, f"{ran} of {total}"
        row["target s"] = f"<= {bound:g}"
        row["met"] = ("yes" if seconds <= bound else "no") if total else "no such stages"
        rows.append(row)
    return pd.DataFrame(rows)
