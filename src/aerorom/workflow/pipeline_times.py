"""Wall time of every stage of a ``dvc repro``: the main job's figures for work on pipeline time.

DVC records what a stage produced, not how long it took. This runs the command (``dvc repro ...``), passes its
output through unchanged (progress bars included), notes when each ``Running stage '<name>':`` line arrives, and
writes one row per stage, slowest first, with the table printed at the end::

    python -m aerorom.workflow.pipeline_times --out reports/pipeline_times.csv -- dvc repro

A stage runs from its line to the next stage's line (DVC runs stages one after another) or to the end of the
command; a stage DVC skipped (``Stage '<name>' didn't change, skipping``) gets 0 s and status ``unchanged``; the
stage running when the command failed gets status ``failed``. The CSV is written atomically, also when the command
fails, and the exit status is the command's.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from aerorom import io

_RUNNING = re.compile(rb"Running stage '([^']+)'")
_SKIPPED = re.compile(rb"Stage '([^']+)' didn't change, skipping")
COLUMNS = ["stage", "seconds", "status", "share_pct"]


@dataclass
class StageTime:
    stage: str
    seconds: float
    status: str  # "ran", "unchanged" or "failed"


def stage_times(events: Iterable[tuple[float, bytes]], end: float, failed: bool = False) -> list[StageTime]:
    """Stage wall times from ``(arrival time [s], output line)`` pairs in order and the command's end time [s]."""
    out: list[StageTime] = []
    current: tuple[str, float] | None = None

    def close(t: float) -> None:
        nonlocal current
        if current is not None:
            out.append(StageTime(current[0], max(t - current[1], 0.0), "ran"))
            current = None

    for t, line in events:
        running, skipped = _RUNNING.search(line), _SKIPPED.search(line)
        if running:
            close(t)
            current = (running.group(1).decode(errors="replace"), t)
        elif skipped:
            close(t)
            out.append(StageTime(skipped.group(1).decode(errors="replace"), 0.0, "unchanged"))
    close(end)
    if failed and out and out[-1].status == "ran":
        out[-1].status = "failed"
    return out


def table(times: Sequence[StageTime]) -> pd.DataFrame:
    """One row per stage, slowest first, with its share of the stages' total [%]."""
    frame = pd.DataFrame([(t.stage, t.seconds, t.status) for t in times], columns=COLUMNS[:3])
    total = float(frame["seconds"].sum()) if len(frame) else 0.0
    frame["share_pct"] = 100.0 * frame["seconds"] / total if total > 0 else 0.0
    return frame.sort_values("seconds", ascending=False, kind="stable").reset_index(drop=True)


def run(command: Sequence[str], out: str | Path | None = None, stream=None) -> tuple[int, pd.DataFrame]:
    """Run ``command`` with its stdout and stderr passed on to ``stream`` (default: this process's stdout) as they
    arrive; return its exit status and the stage table (also written to ``out`` as CSV, if given)."""
    sink = stream if stream is not None else sys.stdout.buffer
    events: list[tuple[float, bytes]] = []
    pending = b""
    try:
        proc = subprocess.Popen(list(command), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, bufsize=0)
    except OSError as exc:
        raise SystemExit(f"cannot run {' '.join(command)!r}: {exc}") from None
    assert proc.stdout is not None
    try:
        while chunk := os.read(proc.stdout.fileno(), 65536):  # what has arrived, as soon as it arrives
            now = time.monotonic()
            sink.write(chunk)
            sink.flush()
            *lines, pending = (pending + chunk).split(b"\n")
            events.extend((now, line) for line in lines)
    except KeyboardInterrupt:  # Ctrl-C reached the command too (one process group): keep the times so far
        proc.wait()
        if out is not None:
            io.write_csv(out, table(stage_times(events, time.monotonic(), failed=True)), index=False)
        raise
    code = proc.wait()
    end = time.monotonic()
    if pending:
        events.append((end, pending))
    frame = table(stage_times(events, end, failed=code != 0))
    if out is not None:
        io.write_csv(out, frame, index=False)
    return code, frame


def read_table(path: str | os.PathLike) -> pd.DataFrame:
    """A stage-time CSV as :func:`run` writes it; a missing column or a non-numeric time is named with the file."""
    try:
        frame = pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: unreadable stage-time CSV: {exc}") from None
    if missing := [c for c in COLUMNS[:3] if c not in frame.columns]:
        raise ValueError(
            f"{path}: stage-time CSV lacks column(s) {', '.join(missing)} (has {', '.join(frame.columns)})"
        )
    seconds = pd.to_numeric(frame["seconds"], errors="coerce")
    if bad := [str(s) for s, v in zip(frame["stage"], seconds) if not v >= 0]:  # NaN fails too
        raise ValueError(f"{path}: stage time is not a number of seconds >= 0 for {', '.join(bad)}")
    return frame.assign(seconds=seconds.astype(float), stage=frame["stage"].astype(str))


def report(frame: pd.DataFrame, top: int = 10) -> str:
    """The slowest ``top`` stages and the total, as text."""
    ran = frame[frame["status"] != "unchanged"]
    lines = [f"stage wall time (slowest first; {len(ran)} ran, {len(frame) - len(ran)} unchanged):"]
    for row in ran.head(top).itertuples():
        flag = "  FAILED" if row.status == "failed" else ""
        lines.append(f"  {row.seconds:8.1f} s  {row.share_pct:5.1f} %  {row.stage}{flag}")
    lines.append(f"  {float(ran['seconds'].sum()):8.1f} s  in all")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m aerorom.workflow.pipeline_times",
        description="Run a `dvc repro` (after --) and record each stage's wall time, slowest first, as CSV.",
    )
    parser.add_argument("--out", type=Path, help="CSV to write (stage, seconds, status, share_pct)")
    parser.add_argument("--top", type=int, default=10, help="stages to print (default 10)")
    parser.add_argument("command", nargs=argparse.REMAINDER, help="the command, after --")
    args = parser.parse_args(argv)
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        parser.error("give the command after --, e.g. -- dvc repro")
    if args.top < 1:
        parser.error(f"--top must be at least 1, got {args.top}")
    code, frame = run(command, args.out)
    print(report(frame, args.top), flush=True)
    if args.out is not None:
        print(f"stage times: {args.out}", flush=True)
    return code


if __name__ == "__main__":
    raise SystemExit(main())
