"""Robustness of tracking and sweeps: kills, interruptions, resumes and tampered artifacts, with real processes
(the toy Hydra app, tests/helpers/tracking_app), a real MLflow SQLite store, real Optuna storages (SQLite, and
PostgreSQL with an MLflow server for two workers) and the real model registry.

Issue 12 case -> test (module), for the workflow layer:

- kill -9 leaves MLflow runs RUNNING; the next start closes them as KILLED, with a note
    -> test_a_run_left_running_by_kill_9_is_closed_by_the_next_start (here)
- SIGTERM must end a run cleanly -> test_sigterm_ends_the_run_killed (here)
- Ctrl-C ends a single run, not left RUNNING -> test_ctrl_c_ends_a_single_run_killed (here)
- Ctrl-C'd Optuna trials stay RUNNING; the next start closes them (FAIL)
    -> test_stopped_sweep_resumes_and_trials_accumulate (Ctrl-C; its multirun parent run closed KILLED),
       test_trials_left_running_by_an_interrupted_sweep_are_closed_at_the_next_start (kill -9),
       test_interrupted_two_worker_sweep_resumes_on_postgres (two workers Ctrl-C'd at once),
       test_two_workers_closing_the_same_orphan_at_once_do_not_crash (the race of two resuming workers) (here)
- Resume continues the search rather than replaying it, also with two workers on one study
    -> test_resuming_continues_the_search_instead_of_replaying_it,
       test_interrupted_two_worker_sweep_resumes_on_postgres (here);
       distinct points from two seeded workers: test_two_workers_share_one_study_on_postgres (test_scaleout.py)
- A changed search space on resume is refused clearly, leaving no RUNNING trial
    -> test_a_changed_search_space_on_resume_is_refused_clearly (here)
- The champion is loadable without pickle, with a digest check against the registry
    -> test_champion_loads_from_its_files_without_running_artifact_code,
       test_a_replaced_champion_artifact_is_refused,
       test_a_champion_folder_replaced_whole_by_a_consistent_other_model_is_refused (here);
       the pyfunc path and its trust note: test_registered_champion_predicts_like_pirom_load (test_registry.py)
- A failing job or block marks its run (and its multirun parent) FAILED
    -> test_a_failing_job_marks_its_run_and_the_parent_failed,
       test_tracked_run_marks_a_failed_block_failed_and_reraises (here)
- Bad tracking input names the key -> test_non_numeric_metric_is_rejected_naming_the_key,
    test_bad_tracking_value_fails_naming_the_key (here); non-finite registry score:
    test_non_finite_score_is_refused (test_registry.py)
- Reproducible across machines (best-epoch selection): test_retraining_with_the_seed_reproduces_the_fixture_on_any_cpu
    (tests/rom/test_golden.py), test_selection_modes, test_fixed_selection_keeps_the_last_state (tests/rom/test_wing.py)

The other layers: tests/data/test_robustness.py (data files), tests/rom/test_robustness.py (model files, queries),
tests/simulation/test_robustness.py (tracks, solver limits), tests/apps/test_robustness.py (apps, configs).
"""

from __future__ import annotations

import json
import random
import shutil
import signal
import socket
import sqlite3
import subprocess
import sys
from pathlib import Path

import optuna
import pytest
from omegaconf import DictConfig

from aerorom.config import ConfigError
from aerorom.rom import PIROM
from aerorom.workflow.sweeps import HOST_ATTR, PID_ATTR, fail_orphaned_trials
from aerorom.workflow.tracking.multirun import MultirunParentCallback
from aerorom.workflow.tracking.registry import load_champion_files
from aerorom.workflow.tracking.runs import NullRun, tracked_run
from aerorom.workflow.tracking.store import StoreError, check_sqlite_store
from tests.helpers.processes import (
    ROM_SEARCH_SPACE,
    client_for,
    completed,
    completed_trials_readonly,
    compose_toy,
    new_store_at,
    prepare_study,
    run_sweep,
    run_toy,
    runs_of,
    spawn,
    start_holding_run,
    start_sweep,
    start_workers,
    stop,
    study_at,
    sweep_runs,
    toy_args,
    wait_all,
    wait_for_running,
    wait_until,
)

State = optuna.trial.TrialState
COMPLETE, FAIL, RUNNING = State.COMPLETE, State.FAIL, State.RUNNING


# ---------------------------------------------------------------------------------------------- single runs
@pytest.mark.slow
def test_sigterm_ends_the_run_killed(tmp_path, empty_store):
    proc = start_holding_run(tmp_path)
    run = wait_for_running(client_for(tmp_path))
    assert stop(proc, signal.SIGTERM) == 143
    assert client_for(tmp_path).get_run(run.info.run_id).info.status == "KILLED"


@pytest.mark.slow
def test_ctrl_c_ends_a_single_run_killed(tmp_path, empty_store):
    proc = start_holding_run(tmp_path)
    run = wait_for_running(client_for(tmp_path))
    assert stop(proc, signal.SIGINT) != 0
    assert client_for(tmp_path).get_run(run.info.run_id).info.status == "KILLED"


@pytest.mark.slow
def test_a_run_left_running_by_kill_9_is_closed_by_the_next_start(tmp_path, empty_store):
    proc = start_holding_run(tmp_path)
    run = wait_for_running(client_for(tmp_path))
    stop(proc, signal.SIGKILL)
    assert client_for(tmp_path).get_run(run.info.run_id).info.status == "RUNNING"  # what SIGKILL leaves
    with tracked_run(compose_toy(tmp_path), stage="toy"):  # the next start of any stage in this experiment
        pass
    orphan = client_for(tmp_path).get_run(run.info.run_id)
    assert orphan.info.status == "KILLED"
    assert "had ended" in orphan.data.tags["mlflow.note.content"]
    assert all(
        r.info.status == "FINISHED" for r in runs_of(client_for(tmp_path), "toy") if r.info.run_id != run.info.run_id
    )


@pytest.mark.slow
def test_a_failing_job_marks_its_run_and_the_parent_failed(tmp_path, empty_store):
    done = run_toy(tmp_path, "toy.x=0,1", "toy.fail_at_x=1", multirun=True, check=False)
    assert done.returncode != 0 and "toy job asked to fail at x=1" in done.stderr
    runs = runs_of(client_for(tmp_path), "toy")
    status = {r.data.tags["stage"] + (r.data.params.get("toy.x") or ""): r.info.status for r in runs}
    assert status == {"multirun": "FAILED", "toy0": "FINISHED", "toy1": "FAILED"}


@pytest.mark.slow
def test_tracked_run_marks_a_failed_block_failed_and_reraises(tmp_path, empty_store):
    cfg = compose_toy(tmp_path)
    with pytest.raises(RuntimeError, match="boom"):
        with tracked_run(cfg, stage="toy") as run:
            run.log_metrics({"partial": 1.0})
            raise RuntimeError("boom")
    (failed,) = runs_of(client_for(tmp_path), "toy")
    assert failed.info.status == "FAILED" and failed.data.metrics["partial"] == 1.0


@pytest.mark.slow
def test_non_numeric_metric_is_rejected_naming_the_key(tmp_path, empty_store):
    cfg = compose_toy(tmp_path)
    with tracked_run(cfg, stage="toy") as run:
        with pytest.raises(TypeError, match="metric 'lap_time_s' must be a number"):
            run.log_metrics({"lap_time_s": "fast"})
    with pytest.raises(TypeError, match="metric 'v_max_kmh'"):
        NullRun().log_metrics({"v_max_kmh": None})


@pytest.mark.slow
def test_bad_tracking_value_fails_naming_the_key(tmp_path):
    cfg = compose_toy(tmp_path, "tracking.uri=' '")
    with pytest.raises(ConfigError, match="tracking.uri"):
        with tracked_run(cfg, stage="toy"):
            pass
    cfg = compose_toy(tmp_path, "+tracking.colour=red")
    with pytest.raises(ConfigError, match="colour"):
        with tracked_run(cfg, stage="toy"):
            pass


# ------------------------------------------------------------------------------------------ sweeps on SQLite
@pytest.fixture(scope="module")
def interrupted_then_resumed(tmp_path_factory, _empty_store_template):
    """One sweep Ctrl-C'd once two trials are stored, then the same sweep dir resumed with 3 more trials: the
    scenario of the two tests below (built once; they assert their own guarantees on it)."""
    root = tmp_path_factory.mktemp("interrupted")
    new_store_at(root / "mlflow.db", _empty_store_template)
    sweep = root / "multirun" / "resumed"
    # a long sweep, interrupted (Ctrl-C) once two trials are stored
    proc = start_sweep(root, 40, "toy.sleep_s=0.4", fixed_dir=sweep)
    try:
        wait_until(lambda: completed_trials_readonly(root / "optuna.db") >= 2, "the sweep stored no two trials")
    finally:
        stop(proc, signal.SIGINT)
    before = completed(study_at(root))
    folders_before = _job_folders(sweep)
    run_sweep(root, 3, fixed_dir=sweep)
    return root, sweep, before, folders_before


def _job_folders(sweep: Path) -> dict[str, dict[str, bytes]]:
    """Each job folder of a sweep dir -> its JSON files' bytes."""
    return {
        job.name: {str(p.relative_to(job)): p.read_bytes() for p in job.rglob("*.json")}
        for job in sweep.iterdir()
        if job.is_dir() and job.name.isdigit()
    }


@pytest.mark.slow
@pytest.mark.xdist_group("interrupted_sweep")  # its module fixture is built once, on one worker
def test_stopped_sweep_resumes_and_trials_accumulate(interrupted_then_resumed):
    root, _, before, _ = interrupted_then_resumed
    assert 2 <= len(before) < 40
    after = completed(study_at(root))
    assert len(after) == len(before) + 3
    assert {t.number for t in before} <= {t.number for t in after}  # nothing lost
    assert set(after[-1].params) == ROM_SEARCH_SPACE
    # each sweep invocation is one MLflow parent run holding its trials as children
    client = client_for(root)
    runs = runs_of(client, "toy")  # the toy app keeps its sweeps in its own experiment
    parents = [r for r in runs if r.data.tags["stage"] == "multirun"]
    assert len(parents) == 2
    assert sorted(p.info.status for p in parents) == ["FINISHED", "KILLED"]  # the interrupted one is closed too
    resumed = max(parents, key=lambda r: r.info.start_time)
    kids = [r for r in runs if r.data.tags.get("mlflow.parentRunId") == resumed.info.run_id]
    assert len(kids) == 3
    assert resumed.data.metrics["best_objective"] == pytest.approx(min(t.value for t in after))  # whole study


@pytest.mark.slow
def test_resuming_continues_the_search_instead_of_replaying_it(tmp_path, empty_store, _empty_store_template):
    run_sweep(tmp_path, 3)
    first = [t.params for t in study_at(tmp_path).trials]
    # the study as the first sweep left it, in a second project (the determinism check at the end; that a fresh
    # seeded study starts the same way: test_seeded_sampler_proposes_the_same_trials, test_optuna.py)
    other = tmp_path / "again"
    new_store_at(other / "mlflow.db", _empty_store_template)
    shutil.copyfile(tmp_path / "optuna.db", other / "optuna.db")
    run_sweep(tmp_path, 3)  # the same command again
    trials = study_at(tmp_path).trials
    assert len(trials) == 6 and [t.params for t in trials[:3]] == first
    assert all(t.params not in first for t in trials[3:])  # new points, not the start again
    # still deterministic: the same study state continues the same way
    run_sweep(other, 3)
    assert [t.params for t in study_at(other).trials] == [t.params for t in trials]


@pytest.mark.slow
def test_trials_left_running_by_an_interrupted_sweep_are_closed_at_the_next_start(tmp_path, empty_store):
    proc = start_sweep(tmp_path, 40, "toy.sleep_s=2.0")
    try:
        wait_until(lambda: completed_trials_readonly(tmp_path / "optuna.db") >= 1, "the sweep stored no trial")
        # inside the next trial: its row is RUNNING in the storage
        wait_until(lambda: RUNNING in [t.state for t in study_at(tmp_path).trials], "no next trial started")
    finally:
        stop(proc, signal.SIGKILL)  # no chance to clean up: its running trial stays RUNNING
    assert RUNNING in [t.state for t in study_at(tmp_path).trials]
    run_sweep(tmp_path, 1)
    states = [t.state for t in study_at(tmp_path).trials]
    assert RUNNING not in states and FAIL in states


@pytest.mark.slow
@pytest.mark.xdist_group("interrupted_sweep")
def test_a_changed_search_space_on_resume_is_refused_clearly(tmp_path, empty_store, interrupted_then_resumed):
    # a study earlier sweeps stored (a copy of the interrupted and resumed one: its fixture is shared)
    shutil.copyfile(interrupted_then_resumed[0] / "optuna.db", tmp_path / "optuna.db")
    assert completed(study_at(tmp_path))
    done = run_sweep(tmp_path, 2, "model.width=choice(8,12)", check=False)
    assert done.returncode != 0
    assert "searched model.width over" in done.stderr and "hydra.sweeper.study_name" in done.stderr
    assert RUNNING not in [t.state for t in study_at(tmp_path).trials]


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")  # the dropped Ctrl-C, on purpose
def test_a_ctrl_c_swallowed_by_a_finaliser_still_stops_the_next_job():
    # CI: the Ctrl-C landed in a weakref callback of SQLAlchemy's; Python prints "Exception ignored" and goes on
    callback = MultirunParentCallback()
    callback._watch_sigint()
    try:

        class Finalised:
            def __del__(self):
                signal.raise_signal(signal.SIGINT)  # the handler raises inside the finaliser: dropped by Python

        Finalised()
        callback.on_job_start(DictConfig({}))
        raise AssertionError("the next job started after a Ctrl-C")
    except KeyboardInterrupt:
        pass
    finally:
        callback._restore_sigint()


@pytest.mark.slow
def test_two_workers_closing_the_same_orphan_at_once_do_not_crash(tmp_path, monkeypatch):
    # the race CI met on Postgres: both workers saw the orphan RUNNING, one closed it first
    storage = f"sqlite:///{tmp_path / 'race.db'}"
    mine = optuna.create_study(study_name="race", storage=storage)
    trial = mine.ask()
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait(timeout=60)
    mine._storage.set_trial_system_attr(trial._trial_id, HOST_ATTR, socket.gethostname())
    mine._storage.set_trial_system_attr(trial._trial_id, PID_ATTR, str(dead.pid))

    seen = mine.get_trials(deepcopy=False, states=(RUNNING,))  # my view, before the other
    assert fail_orphaned_trials(optuna.load_study(study_name="race", storage=storage)) == [trial.number]
    monkeypatch.setattr(mine, "get_trials", lambda **_: seen)
    assert fail_orphaned_trials(mine) == []  # already closed by the other worker: skipped, not raised
    assert optuna.load_study(study_name="race", storage=storage).trials[0].state == FAIL


def test_a_trial_interrupted_before_its_owner_was_written_is_closed_once_it_is_clearly_orphaned(tmp_path):
    # Ctrl-C between Optuna creating the trial and the sampler writing its owner left it RUNNING for ever
    storage = f"sqlite:///{tmp_path / 'unowned.db'}"
    study = optuna.create_study(study_name="unowned", storage=storage)
    trial = study.ask()  # RUNNING, no owner: what the interrupted worker left
    assert fail_orphaned_trials(study) == []  # seconds old: a live worker may be about to write its owner
    assert study.trials[0].state == RUNNING
    assert fail_orphaned_trials(study, unowned_after_s=0.0) == [trial.number]
    assert optuna.load_study(study_name="unowned", storage=storage).trials[0].state == FAIL


# ------------------------------------------------------------------- two workers on PostgreSQL, MLflow server
@pytest.mark.slow
@pytest.mark.xdist_group("services")  # the PostgreSQL and MLflow servers start once, on the worker of test_scaleout
def test_interrupted_two_worker_sweep_resumes_on_postgres(tmp_path, postgres, mlflow_server):
    name = "pg_interrupted"
    study = prepare_study(postgres, mlflow_server, name)
    procs = start_workers(tmp_path, name, 40, postgres, mlflow_server, "toy.sleep_s=0.4")
    try:
        wait_until(
            lambda: sum(t.state == COMPLETE for t in study.get_trials(deepcopy=False)) >= 4,
            "the two workers stored no four trials",
            timeout=180,
            poll=0.5,
        )
    finally:
        for proc in procs:
            proc.send_signal(signal.SIGINT)  # Ctrl-C both workers mid-sweep
        for proc in procs:
            stop(proc, None)
    before = [t for t in study.get_trials() if t.state == COMPLETE]
    assert 4 <= len(before) < 80

    # resumed by the same two workers (any machine with the storage URL could be one), 2 more trials each
    wait_all(start_workers(tmp_path, name, 2, postgres, mlflow_server), tmp_path)
    trials = study.get_trials()
    after = [t for t in trials if t.state == COMPLETE]
    assert len(after) == len(before) + 4
    assert {t.number for t in before} <= {t.number for t in after}  # nothing lost
    assert len({t.number for t in trials}) == len(trials)  # nothing duplicated
    interrupted = [t for t in trials if t.state != COMPLETE]
    # at most the one trial each worker had in flight when stopped, marked FAIL when the sweep resumed
    assert len(interrupted) <= 2 and {t.state for t in interrupted} <= {FAIL}
    # MLflow: 4 parent runs (2 interrupted and closed as KILLED, 2 resumed), every completed trial logged once
    _, parents, children = sweep_runs(mlflow_server, name)
    assert sorted(p.info.status for p in parents) == ["FINISHED", "FINISHED", "KILLED", "KILLED"]
    finished = [c for c in children if c.info.status == "FINISHED"]
    assert len(after) <= len(finished) <= len(after) + 2
    logged = sorted(c.data.metrics["objective"] for c in finished)
    for value in (t.value for t in after):
        assert value == pytest.approx(logged.pop(min(range(len(logged)), key=lambda i: abs(logged[i] - value))))


# ----------------------------------------------------------------------------------- the champion's artifact
@pytest.mark.slow
def test_champion_loads_from_its_files_without_running_artifact_code(tmp_path, two_roms, register_both):
    uri = register_both()
    best = min(two_roms, key=lambda n: two_roms[n][1])
    rom = load_champion_files(uri, dest=str(tmp_path / "download"))
    assert rom.predict(4.0, 0.02, 4e5) == PIROM.load(two_roms[best][0]).predict(4.0, 0.02, 4e5)
    assert not list((tmp_path / "mlartifacts").rglob("*.pkl"))  # a model from code: no pickle in the store


@pytest.mark.slow
def test_a_replaced_champion_artifact_is_refused(tmp_path, two_roms, register_both):
    uri = register_both()
    best = min(two_roms, key=lambda n: two_roms[n][1])
    other = next(n for n in two_roms if n != best)
    for stored in (tmp_path / "mlartifacts").rglob("weights.npz"):
        if PIROM.load(stored.parent).name == best:  # swap the champion's weights for the other model's
            stored.write_bytes((two_roms[other][0] / "weights.npz").read_bytes())
    with pytest.raises(ValueError, match="does not match"):
        load_champion_files(uri, dest=str(tmp_path / "download"))


@pytest.mark.slow
def test_a_champion_folder_replaced_whole_by_a_consistent_other_model_is_refused(tmp_path, two_roms, register_both):
    """Weights and meta.json swapped together: the folder is self-consistent, only the registry's digest tells."""
    uri = register_both()
    best = min(two_roms, key=lambda n: two_roms[n][1])
    other = next(n for n in two_roms if n != best)
    swapped = 0
    for stored in (tmp_path / "mlartifacts").rglob("weights.npz"):
        if PIROM.load(stored.parent).name == best:
            for name in ("weights.npz", "meta.json"):
                (stored.parent / name).write_bytes((two_roms[other][0] / name).read_bytes())
            assert PIROM.load(stored.parent).name == other  # a model that loads on its own
            swapped += 1
    assert swapped >= 1
    with pytest.raises(ValueError, match="the artifact was replaced after registration"):
        load_champion_files(uri, dest=str(tmp_path / "download"))


# ------------------------------------------------------------------------------ the store: damage, first use
def _damaged_copy(tmp_path) -> Path:
    """A real store (one finished toy run, logged in this process) with 16 KB of random bytes written into its
    middle."""
    with tracked_run(compose_toy(tmp_path), stage="toy") as run:
        run.log_metrics({"objective": 1.0, "x": 0.0})
    copy = tmp_path / "damaged.db"
    data = bytearray((tmp_path / "mlflow.db").read_bytes())
    middle = len(data) // 2
    data[middle : middle + 16384] = random.Random(0).randbytes(16384)
    copy.write_bytes(bytes(data))
    with sqlite3.connect(copy) as con:
        try:
            verdict = con.execute("PRAGMA integrity_check").fetchone()[0]
        except sqlite3.DatabaseError as exc:
            verdict = str(exc)
    assert verdict != "ok", "the random bytes missed every page in use"
    return copy


@pytest.mark.slow
def test_a_damaged_store_is_refused_and_left_as_it_was(tmp_path, empty_store):
    copy = _damaged_copy(tmp_path)
    before = copy.read_bytes()
    cfg = compose_toy(tmp_path, f"tracking.uri=sqlite:///{copy}")
    with pytest.raises(StoreError, match=rf"MLflow store {copy} is damaged .*restore it from a backup"):
        with tracked_run(cfg, stage="toy"):
            pytest.fail("the block ran on a damaged store")
    assert copy.read_bytes() == before
    assert check_sqlite_store(tmp_path / "mlflow.db") is None  # the original store still passes
    assert [r.info.status for r in runs_of(client_for(tmp_path), "toy")] == ["FINISHED"]


def test_a_file_that_is_no_database_is_refused_in_one_line(tmp_path):
    notes = tmp_path / "notes.db"
    notes.write_text("my notes, not a database\n" * 100)
    cfg = compose_toy(tmp_path, f"tracking.uri=sqlite:///{notes}")
    with pytest.raises(StoreError, match=rf"^MLflow store {notes} is not a SQLite database; restore"):
        with tracked_run(cfg, stage="toy"):
            pass
    assert notes.read_text() == "my notes, not a database\n" * 100


@pytest.mark.slow
def test_three_apps_starting_together_on_a_new_store_all_log_their_run(tmp_path):
    """The store does not exist yet: all three create it at once (MLflow's schema migrations raced before)."""
    args = [toy_args(tmp_path, f"hydra.run.dir={tmp_path}/outputs/{i}", f"toy.x={i}") for i in range(3)]
    procs = [spawn(a, tmp_path, stderr=subprocess.PIPE) for a in args]
    errors = [p.communicate(timeout=300)[1].decode()[-2000:] for p in procs]
    assert [p.returncode for p in procs] == [0, 0, 0], errors
    runs = runs_of(client_for(tmp_path), "toy")
    assert sorted(r.data.params["toy.x"] for r in runs) == ["0", "1", "2"]
    assert {r.info.status for r in runs} == {"FINISHED"}
    assert check_sqlite_store(tmp_path / "mlflow.db") is None


# ------------------------------------------------------------------------------ a sweep resumed into its dir
@pytest.mark.slow
@pytest.mark.xdist_group("interrupted_sweep")
def test_a_sweep_resumed_into_its_dir_keeps_every_finished_trials_folder(interrupted_then_resumed):
    """Ctrl-C mid-sweep, then the same sweep dir again: Hydra numbered the new jobs from 0 and wrote their models
    and metrics over the earlier trials' folders; now every job claims a folder no earlier job had."""
    root, sweep, first, folders_before = interrupted_then_resumed
    kept = {name: files for name, files in folders_before.items() if files}
    assert len(kept) >= len(first)  # each finished trial wrote its metrics into a folder of its own
    trials = completed(study_at(root))
    assert len(trials) == len(first) + 3
    after = _job_folders(sweep)
    assert {name: after[name] for name in kept} == kept  # the earlier trials' folders are untouched
    objectives = sorted(
        json.loads(metrics.read_text())["objective"]
        for name in after
        for metrics in (sweep / name / "metrics" / "toy").glob("*.json")
    )
    assert objectives == pytest.approx(sorted(t.value for t in trials))  # one folder per finished trial


# ------------------------------------------------------------------------------ saving through a link
def test_saving_through_a_linked_model_folder_updates_its_target_and_keeps_the_link(tmp_path, two_roms):
    short, longer = (PIROM.load(two_roms[n][0]) for n in ("short", "longer"))
    target = tmp_path / "store" / "iteration2"
    short.save(target)
    link = tmp_path / "models" / "iteration2"
    link.parent.mkdir()
    link.symlink_to(target, target_is_directory=True)
    # a writer killed mid-save through the link left a staging link (its pid no longer exists)
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait(timeout=60)
    stale = link.parent / f".iteration2.{dead.pid}.new-x.tmp"
    stale.symlink_to(tmp_path / "gone", target_is_directory=True)
    stale_in_target = target.parent / f".iteration2.{dead.pid}.old-y.tmp"
    stale_in_target.symlink_to(tmp_path / "gone", target_is_directory=True)

    longer.save(link)
    assert link.is_symlink() and link.resolve() == target.resolve()
    assert PIROM.load(target).name == "longer" and PIROM.load(link).name == "longer"
    assert not stale.is_symlink() and not stale_in_target.is_symlink()  # both stale entries removed
    assert sorted(p.name for p in target.parent.iterdir()) == ["iteration2"]
    assert sorted(p.name for p in link.parent.iterdir()) == ["iteration2"]
