"""``aerorom-repro``: the DVC pipeline's stages run as many at a time as the machine has cores, each timed.

``dvc repro`` runs one stage after another, and most of the study's stages are one Python process on one core
(imports, laps, figures): on a 2-core machine half of it idles. DVC itself supports stages run side by side: it
releases its repository lock while a stage's command runs and guards every stage's deps and outs with its read and
write locks, so separate ``dvc repro --single-item <stage>`` processes on two stages neither of which depends on the
other run at once, and each records its stage in ``dvc.lock`` under the repository lock. This runs them so::

    aerorom-repro                          # the whole pipeline, one stage a core (what `dvc repro` would run)
    aerorom-repro simulate@iteration1      # a target and what it depends on
    aerorom-repro --jobs 1 --force         # one at a time, every stage

Which stages: ``dvc status`` names the stages whose deps, params or outs changed; those and every stage downstream
of them are run, in dependency order, each as soon as the stages it depends on have finished, the longest first by
the last full run's times (``reports/pipeline_times.csv``, README command 1's). A downstream stage whose inputs came
out unchanged is skipped by DVC, as ``dvc repro`` skips it. Each stage's output goes to
``outputs/repro/<stage>.log`` and is printed when the stage ends (as ninja prints a job's), so two stages' lines never
interleave; a progress bar names the stages running. A failing stage stops further launches; the stages running
finish and are recorded (nothing computed is lost), and the exit status is 1.

The stage-time CSV (``--out``, the report draws it) has one row per stage, slowest first: ``stage, seconds, status``
(``ran``, ``unchanged``: up to date, or skipped by DVC, ``failed``), ``share_pct`` (of the stages' summed time) and
``start_s, end_s`` (from the run's start): with stages side by side the wall time is the union of the intervals,
less than the sum.
"""

from __future__ import annotations

import argparse
import json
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

COLUMNS = ["stage", "seconds", "status", "share_pct", "start_s", "end_s"]
DVC = [sys.executable, "-m", "dvc"]  # the DVC of this environment, whatever PATH holds
LOG_DIR = Path("outputs") / "repro"
# The last full run's stage times: ready stages start longest first. In name order the wing-config loop started
# simulate@iteration4 (46 s) only after evaluate@wing and floor, and one core idled through its last 31 s.
LAST_TIMES = Path("reports") / "pipeline_times.csv"
# Side by side, each stage gets one thread per numeric library (unless the caller set one): the parallelism is across
# stages. With two BLAS threads, evaluate@wing beside two busy processes took 51 s (45 user-s, spinning) against
# 31 s with one; alone it takes 20 s either way, with the same figures.
THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
_NODE = re.compile(r'^"([^"]+)";$', re.M)
_EDGE = re.compile(r'^"([^"]+)" -> "([^"]+)";$', re.M)
_SKIPPED = b"didn't change, skipping"


@dataclass
class StageTime:
    stage: str
    seconds: float
    status: str  # "ran", "unchanged" or "failed"
    start_s: float = float("nan")  # from the run's start; NaN for a stage that was up to date (not started)
    end_s: float = float("nan")


def pipeline(cwd: Path) -> tuple[dict[str, set[str]], set[str]]:
    """The pipeline's stages, each with the stages it depends on (``dvc dag``), and the stages ``dvc status`` finds
    changed; both DVC commands run at once (each is ~2-3 s of DVC starting up)."""
    commands = (["dag", "--dot"], ["status", "--json"])
    pipe = subprocess.PIPE
    procs = [subprocess.Popen([*DVC, *c], cwd=cwd, stdout=pipe, stderr=pipe, text=True) for c in commands]
    (dag, dag_err), (status, status_err) = (proc.communicate() for proc in procs)
    for command, proc, err in zip(commands, procs, (dag_err, status_err)):
        if proc.returncode != 0:
            raise SystemExit(f"dvc {command[0]} failed in {cwd}: {(err.strip() or 'no output').splitlines()[-1]}")
    upstream: dict[str, set[str]] = {name: set() for name in _NODE.findall(dag)}
    for before, after in _EDGE.findall(dag):
        upstream.setdefault(before, set())
        upstream.setdefault(after, set()).add(before)
    return upstream, set(json.loads(status or "{}")) & set(upstream)


def stages_to_run(
    upstream: dict[str, set[str]], changed: set[str], targets: Iterable[str] = (), force: bool = False
) -> set[str]:
    """The stages to start: within the targets and what they depend on (every stage without targets), the changed
    stages and every stage downstream of one (all of them with ``force``). An unknown target is named."""
    targets = list(targets)
    if unknown := [t for t in targets if t not in upstream]:
        raise SystemExit(f"no stage {', '.join(map(repr, unknown))} in dvc.yaml (stages: {', '.join(upstream)})")
    scope = set(targets) or set(upstream)
    while needed := set().union(*(upstream[s] for s in scope)) - scope:
        scope |= needed
    if force:
        return scope
    run = changed & scope
    while after := {s for s in scope - run if upstream[s] & run}:  # downstream of a stage that runs, it may change
        run |= after
    return run


def _last_seconds(path: Path) -> dict[str, float]:
    """The stage times in ``path`` (a stage-time CSV), or none if it is missing or unreadable."""
    try:
        frame = read_table(path)
    except (OSError, ValueError):  # none yet, or unreadable: the name order
        return {}
    return dict(zip(frame["stage"], frame["seconds"]))


def _flattened(raw: bytes) -> bytes:
    """A log as a terminal would leave it: of each line rewritten with carriage returns (progress bars), the last."""
    lines = [line.rstrip(b"\r").rsplit(b"\r", 1)[-1] for line in raw.split(b"\n")]
    return b"\n".join(lines)


def run(
    cwd: str | os.PathLike = ".",
    targets: Sequence[str] = (),
    jobs: int | None = None,
    force: bool = False,
    out: str | os.PathLike | None = None,
    stream=None,
) -> tuple[int, pd.DataFrame]:
    """Run the pipeline in ``cwd`` as described in the module doc; return the exit status (0, or 1 if a stage
    failed) and the stage table (also written to ``out`` as CSV, if given)."""
    from tqdm.auto import tqdm

    cwd = Path(cwd)
    jobs = jobs or len(os.sched_getaffinity(0))
    sink = stream if stream is not None else sys.stdout.buffer
    csv = cwd / out if out is not None else None
    upstream, changed = pipeline(cwd)
    todo = stages_to_run(upstream, changed, targets, force)
    scope = stages_to_run(upstream, set(), targets, force=True)
    times = [StageTime(s, 0.0, "unchanged") for s in sorted(scope - todo)]
    last = _last_seconds(cwd / LAST_TIMES)
    (cwd / LOG_DIR).mkdir(parents=True, exist_ok=True)
    env = {**{var: "1" for var in THREAD_VARS}, **os.environ} if jobs > 1 else None
    start = time.monotonic()
    running: dict[str, tuple[subprocess.Popen, float, Path]] = {}
    waiting, done, failed = set(todo), set(), []
    bar = tqdm(total=len(todo), desc="stages", unit="stage", disable=not todo, file=sys.stderr)
    if todo:
        bar.write(f"{len(todo)} stage(s) to run, {jobs} at a time; each one's output: {LOG_DIR}/<stage>.log")

    def finish(stage: str, code: int) -> None:
        _, began, log = running.pop(stage)
        end = time.monotonic()
        raw = log.read_bytes()
        status = "failed" if code != 0 else "unchanged" if _SKIPPED in raw and b"Running stage" not in raw else "ran"
        times.append(StageTime(stage, end - began, status, began - start, end - start))
        done.add(stage)
        if code != 0:
            failed.append(stage)
        head = f"== {stage}: {status} in {end - began:.1f} s" + (f" (exit {code}; log {log})" if code else "")
        bar.clear()
        sink.write(_flattened(raw).rstrip(b"\n") + b"\n" + head.encode() + b"\n")
        sink.flush()
        bar.update(1)

    try:
        while waiting or running:
            ready = [s for s in waiting if not (upstream[s] & todo) - done] if not failed else []
            for stage in sorted(ready, key=lambda s: (-last.get(s, 0.0), s))[: max(jobs - len(running), 0)]:
                waiting.discard(stage)
                log = cwd / LOG_DIR / f"{stage}.log"
                with open(log, "wb") as handle:  # the child holds its own descriptor
                    cmd = [*DVC, "--wait-for-lock", "repro", "--single-item", stage] + (["--force"] if force else [])
                    proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=handle, stderr=subprocess.STDOUT)
                running[stage] = (proc, time.monotonic(), log)
            if failed and not running:
                break
            if bar.postfix != (names := ", ".join(running)):  # a line per change, also in a log
                bar.set_postfix_str(names)
            time.sleep(0.1)
            for stage, (proc, _, _) in list(running.items()):
                if (code := proc.poll()) is not None:
                    finish(stage, code)
    except KeyboardInterrupt:  # Ctrl-C reached the stages too (one process group): keep the times so far
        for stage, (proc, _, _) in list(running.items()):
            finish(stage, proc.wait())
        _write(csv, times)
        raise
    finally:
        bar.close()
    frame = _write(csv, times)
    if failed:
        left = sorted(waiting)
        sink.write(f"stage(s) {', '.join(failed)} failed; not run: {', '.join(left) or 'none'}\n".encode())
    return (1 if failed else 0), frame


def _write(path: Path | None, times: Sequence[StageTime]) -> pd.DataFrame:
    frame = table(times)
    if path is not None:
        io.write_csv(path, frame, index=False)
    return frame


def table(times: Sequence[StageTime]) -> pd.DataFrame:
    """One row per stage, slowest first, with its share of the stages' total [%]."""
    rows = [(t.stage, t.seconds, t.status, t.start_s, t.end_s) for t in times]
    frame = pd.DataFrame(rows, columns=[c for c in COLUMNS if c != "share_pct"])
    total = float(frame["seconds"].sum()) if len(frame) else 0.0
    frame.insert(3, "share_pct", 100.0 * frame["seconds"] / total if total > 0 else 0.0)
    return frame.sort_values("seconds", ascending=False, kind="stable").reset_index(drop=True)


def wall_seconds(frame: pd.DataFrame) -> float:
    """The wall time the stages of ``frame`` took together [s]: the union of the intervals of the stages that have
    one (run side by side) plus the times of those without (a file of a sequential ``dvc repro`` has none)."""
    if "start_s" not in frame or "end_s" not in frame:
        return float(frame["seconds"].sum())
    spans = frame.dropna(subset=["start_s", "end_s"])
    total = float(frame.drop(index=spans.index)["seconds"].sum())
    reach = -float("inf")
    for begin, end in sorted(zip(spans["start_s"], spans["end_s"])):
        total += max(end - max(begin, reach), 0.0)
        reach = max(reach, end)
    return total


def read_table(path: str | os.PathLike) -> pd.DataFrame:
    """A stage-time CSV as :func:`run` writes it (``start_s``, ``end_s`` optional: earlier files lack them); a
    missing column or a non-numeric time is named with the file."""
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
    """The slowest ``top`` stages, their sum and the wall time, as text."""
    ran = frame[frame["status"] != "unchanged"]
    lines = [f"stage wall time (slowest first; {len(ran)} ran, {len(frame) - len(ran)} unchanged):"]
    for row in ran.head(top).itertuples():
        flag = "  FAILED" if row.status == "failed" else ""
        lines.append(f"  {row.seconds:8.1f} s  {row.share_pct:5.1f} %  {row.stage}{flag}")
    lines.append(f"  {float(ran['seconds'].sum()):8.1f} s  the stages' sum; {wall_seconds(frame):.1f} s wall time")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="aerorom-repro",
        description="`dvc repro`, as many independent stages at a time as there are cores, each stage timed.",
    )
    parser.add_argument("targets", nargs="*", help="stages to reproduce with what they depend on (default: all)")
    parser.add_argument("-j", "--jobs", type=int, help="stages at a time (default: one a core)")
    parser.add_argument("-f", "--force", action="store_true", help="run every stage in scope, changed or not")
    parser.add_argument("--out", type=Path, help="stage-time CSV to write (relative to the project)")
    args = parser.parse_args(argv)
    if args.jobs is not None and args.jobs < 1:
        parser.error(f"--jobs must be at least 1, got {args.jobs}")
    code, frame = run(".", args.targets, args.jobs, args.force, args.out)
    print(report(frame), flush=True)
    if args.out is not None:
        print(f"stage times: {args.out}", flush=True)
    return code


if __name__ == "__main__":
    raise SystemExit(main())
