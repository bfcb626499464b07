"""Stage wall times of a real `dvc repro` (a two-stage project in a temp dir): every stage that ran, slowest first,
the skipped ones at 0 s, a failing stage flagged and the command's exit status kept."""

from __future__ import annotations

import io
import subprocess
import sys
import textwrap
from pathlib import Path

import pandas as pd
import pytest

from aerorom.workflow.pipeline_times import main, run, stage_times

DVC = [sys.executable, "-m", "dvc"]
STEP = "import pathlib, sys, time\ntime.sleep(float(sys.argv[1]))\npathlib.Path(sys.argv[2]).write_text('x')\n"


def _project(tmp_path: Path, fail: bool = False) -> Path:
    subprocess.run([*DVC, "init", "--no-scm", "-q"], cwd=tmp_path, check=True)
    (tmp_path / "step.py").write_text(STEP)
    sleep = f"{sys.executable} step.py"
    last = f"{sys.executable} -c 'raise SystemExit(3)'" if fail else f"{sleep} 0.1 b.txt"
    (tmp_path / "dvc.yaml").write_text(
        textwrap.dedent(
            f"""\
            stages:
              slow:
                cmd: {sleep} 3.0 a.txt
                outs: [a.txt]
              quick:
                cmd: {last}
                deps: [a.txt]
                outs: [b.txt]
            """
        )
    )
    return tmp_path


@pytest.mark.slow
def test_every_stage_is_timed_slowest_first_and_unchanged_ones_at_zero(tmp_path, monkeypatch):
    project = _project(tmp_path)
    monkeypatch.chdir(project)
    passed = io.BytesIO()
    code, frame = run([*DVC, "repro"], project / "times.csv", stream=passed)
    assert code == 0
    assert b"Running stage 'slow'" in passed.getvalue()  # the command's output is passed on
    assert list(frame["stage"]) == ["slow", "quick"] and set(frame["status"]) == {"ran"}
    # the slow stage is timed at its sleep at least; the quick one (0.1 s of sleep plus a Python start, which takes
    # over a second on a loaded machine) below it
    assert frame.loc[0, "seconds"] >= 3.0 and frame.loc[1, "seconds"] < frame.loc[0, "seconds"]
    assert frame["share_pct"].sum() == pytest.approx(100.0)
    pd.testing.assert_frame_equal(pd.read_csv(project / "times.csv"), frame, check_dtype=False)
    code, again = run([*DVC, "repro"], None, stream=io.BytesIO())  # nothing changed: both skipped
    assert code == 0 and set(again["status"]) == {"unchanged"} and again["seconds"].sum() == 0.0


@pytest.mark.slow
def test_a_failing_stage_is_flagged_and_the_exit_status_kept(tmp_path, monkeypatch, capsys):
    project = _project(tmp_path, fail=True)
    monkeypatch.chdir(project)
    code = main(["--out", str(project / "times.csv"), "--", *DVC, "repro"])
    assert code != 0
    frame = pd.read_csv(project / "times.csv")
    assert frame.set_index("stage").loc["quick", "status"] == "failed"
    assert frame.set_index("stage").loc["slow", "status"] == "ran"
    assert "FAILED" in capsys.readouterr().out


def test_times_run_from_each_stage_line_to_the_next():
    events = [
        (0.0, b"Stage 'data' didn't change, skipping"),
        (1.0, b"Running stage 'train':"),
        (1.5, b"train: 50%\r"),
        (4.0, b"Running stage 'report':"),
    ]
    times = stage_times(events, end=4.5)
    assert [(t.stage, t.seconds, t.status) for t in times] == [
        ("data", 0.0, "unchanged"),
        ("train", 3.0, "ran"),
        ("report", 0.5, "ran"),
    ]


def test_no_command_is_a_clear_error(capsys):
    with pytest.raises(SystemExit):
        main(["--out", "x.csv"])
    assert "give the command after --" in capsys.readouterr().err
