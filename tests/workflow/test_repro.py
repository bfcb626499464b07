"""``aerorom-repro`` on a real DVC project in a temp dir: independent stages run side by side, a stage waits for the
ones it depends on, only what changed (and what is downstream of it) is started, a failing stage stops new launches
while the ones running are kept, and each stage is timed."""

from __future__ import annotations

import io
import subprocess
import sys
import textwrap
from pathlib import Path

import pandas as pd
import pytest

from aerorom.workflow.repro import (
    THREAD_VARS,
    StageTime,
    main,
    read_table,
    run,
    stages_to_run,
    table,
    wall_seconds,
)

DVC = [sys.executable, "-m", "dvc"]
# step.py <out> [<other stage's marker>]: mark that it started, wait (up to 60 s) for the other stage's marker if
# given, then write its output: two stages waiting for each other only finish if they run at the same time
STEP = textwrap.dedent(
    """\
    import os, pathlib, sys, time
    out = pathlib.Path(sys.argv[1])
    pathlib.Path(out.name + ".started").write_text("x")
    if len(sys.argv) > 2:
        deadline = time.monotonic() + 60
        while not pathlib.Path(sys.argv[2]).exists():
            if time.monotonic() > deadline:
                raise SystemExit("the other stage never started")
            time.sleep(0.05)
    threads = os.environ.get("OMP_NUM_THREADS", "unset")
    out.write_text(sys.argv[1] + pathlib.Path("param.txt").read_text() + " threads " + threads)
    """
)


def _project(tmp_path: Path, last: str = "") -> Path:
    """Stages ``left`` and ``right`` (each waits until the other has started), ``join`` after both."""
    subprocess.run([*DVC, "init", "--no-scm", "-q"], cwd=tmp_path, check=True)
    (tmp_path / "step.py").write_text(STEP)
    (tmp_path / "param.txt").write_text("1")
    py = sys.executable
    join = last or f"{py} step.py c.txt"
    (tmp_path / "dvc.yaml").write_text(
        textwrap.dedent(
            f"""\
            stages:
              left:
                cmd: {py} step.py a.txt b.txt.started
                deps: [param.txt]
                outs: [a.txt]
              right:
                cmd: {py} step.py b.txt a.txt.started
                deps: [param.txt]
                outs: [b.txt]
              join:
                cmd: {join}
                deps: [a.txt, b.txt]
                outs: [c.txt]
            """
        )
    )
    return tmp_path


def _clean(project: Path) -> None:
    for marker in project.glob("*.started"):
        marker.unlink()


def _status(project: Path) -> str:
    return subprocess.run([*DVC, "status"], cwd=project, capture_output=True, text=True, check=True).stdout


@pytest.fixture(scope="module")
def first_run(tmp_path_factory):
    """The project run once, two stages at a time, no thread count set by the caller: (project, status, table,
    output)."""
    project = _project(tmp_path_factory.mktemp("repro"))
    passed = io.BytesIO()
    with pytest.MonkeyPatch.context() as patch:
        for var in THREAD_VARS:
            patch.delenv(var, raising=False)
        code, frame = run(project, jobs=2, out="times.csv", stream=passed)
    return project, code, frame, passed.getvalue()


@pytest.mark.slow
@pytest.mark.xdist_group("repro")  # the module's project is built once, on one worker
def test_independent_stages_run_side_by_side_and_a_dependent_one_after_both(first_run):
    project, code, frame, passed = first_run
    assert code == 0, passed.decode()
    rows = frame.set_index("stage")
    assert set(rows["status"]) == {"ran"}
    # left and right each waited for the other: both finished, so they overlapped; join started after both ended
    assert rows.loc["join", "start_s"] >= max(rows.loc["left", "end_s"], rows.loc["right", "end_s"])
    assert wall_seconds(frame) < frame["seconds"].sum()  # the overlap counted once
    assert (project / "c.txt").read_text() == "c.txt1 threads 1"  # one thread per library, side by side
    assert b"== left: ran in" in passed  # each stage's output printed when it ends
    pd.testing.assert_frame_equal(read_table(project / "times.csv"), frame, check_dtype=False)
    assert "Data and pipelines are up to date" in _status(project)  # dvc.lock holds every stage


@pytest.mark.slow
@pytest.mark.xdist_group("repro")
def test_only_changed_stages_and_their_downstream_are_started(first_run):
    project = first_run[0]
    code, again = run(project, jobs=2, stream=io.BytesIO())  # nothing changed: nothing started
    assert code == 0 and set(again["status"]) == {"unchanged"} and again["start_s"].isna().all()
    # targets with what they depend on, forced: join is outside the scope
    _clean(project)
    code, forced = run(project, ["left", "right"], jobs=2, force=True, stream=io.BytesIO())
    assert code == 0 and sorted(forced["stage"]) == ["left", "right"] and set(forced["status"]) == {"ran"}
    (project / "param.txt").write_text("2")  # a changed dep: every stage after it runs too
    _clean(project)
    code, changed = run(project, jobs=2, stream=io.BytesIO())
    assert code == 0 and set(changed["status"]) == {"ran"} and len(changed) == 3
    assert (project / "c.txt").read_text() == "c.txt2 threads 1"


@pytest.mark.slow
def test_a_failing_stage_stops_new_launches_and_keeps_what_ran(tmp_path):
    project = _project(tmp_path, last=f"{sys.executable} -c 'raise SystemExit(3)'")
    passed = io.BytesIO()
    code, frame = run(project, jobs=2, out="times.csv", stream=passed)
    assert code == 1
    rows = read_table(project / "times.csv").set_index("stage")
    assert rows.loc["join", "status"] == "failed" and set(rows.loc[["left", "right"], "status"]) == {"ran"}
    assert b"join failed" in passed.getvalue() and (project / "outputs" / "repro" / "join.log").is_file()
    status = _status(project)
    assert "join:" in status and "left:" not in status and "right:" not in status  # the stages that ran are kept


def test_the_scope_is_the_targets_and_what_they_need_and_what_runs_is_what_changed_and_after():
    upstream = {"data": set(), "train": {"data"}, "lap": {"train"}, "other": {"data"}, "report": {"lap", "other"}}
    assert stages_to_run(upstream, {"train"}) == {"train", "lap", "report"}
    assert stages_to_run(upstream, {"train", "other"}, targets=["lap"]) == {"train", "lap"}
    assert stages_to_run(upstream, set(), targets=["lap"], force=True) == {"data", "train", "lap"}
    assert stages_to_run(upstream, set()) == set()
    with pytest.raises(SystemExit, match="no stage 'nope' in dvc.yaml"):
        stages_to_run(upstream, set(), targets=["nope"])


@pytest.mark.slow
def test_ready_stages_start_longest_first_by_the_last_full_runs_times(tmp_path):
    """With one stage at a time, of two stages ready at once the one the last full run's stage times
    (reports/pipeline_times.csv) say is longer starts first, against the name order."""
    subprocess.run([*DVC, "init", "--no-scm", "-q"], cwd=tmp_path, check=True)
    py = sys.executable
    stage = "{name}:\n    cmd: {py} -c \"open('{name}.txt', 'w').write('x')\"\n    outs: [{name}.txt]\n"
    (tmp_path / "dvc.yaml").write_text("stages:\n" + "".join("  " + stage.format(name=n, py=py) for n in "xy"))
    (tmp_path / "reports").mkdir()
    (tmp_path / "reports" / "pipeline_times.csv").write_text("stage,seconds,status\ny,50.0,ran\nx,3.0,ran\n")
    code, frame = run(tmp_path, jobs=1, stream=io.BytesIO())
    starts = frame.set_index("stage")["start_s"]
    assert code == 0 and starts["y"] < starts["x"]


def test_wall_time_is_the_union_of_the_intervals_or_the_sum_without_them():
    side_by_side = table(
        [
            StageTime("a", 4.0, "ran", 0.0, 4.0),
            StageTime("b", 3.0, "ran", 1.0, 4.0),
            StageTime("c", 2.0, "ran", 5.0, 7.0),
        ]
        + [StageTime("d", 0.0, "unchanged")]
    )
    assert wall_seconds(side_by_side) == pytest.approx(6.0)  # [0, 4] and [5, 7]
    sequential = pd.DataFrame({"stage": ["a", "b"], "seconds": [4.0, 3.0], "status": ["ran", "ran"]})
    assert wall_seconds(sequential) == pytest.approx(7.0)  # an earlier file, without intervals


def test_bad_arguments_are_clear_errors(capsys):
    with pytest.raises(SystemExit):
        main(["--jobs", "0"])
    assert "--jobs must be at least 1, got 0" in capsys.readouterr().err
