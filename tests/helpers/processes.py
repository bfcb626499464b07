"""Running the project's apps as a user does, in their own processes (no tests here).

- ``clean_env``: the environment without the user's redirects (MLflow and Optuna URIs, ...), so a test's runs go
  to its own temporary stores.
- ``cli``: a console script (``aerorom-<app>``) run to completion.
- The toy Hydra app (tests/helpers/tracking_app), the workflow tests' stand-in for a stage app: single runs,
  multiruns, Optuna sweeps (``hparams_search=rom_optuna``) on SQLite, and long runs to interrupt.
- Sweep workers sharing one study on PostgreSQL and MLflow as a server (fixtures in tests/helpers/services.py).
- ``small_disk`` / ``fill``: a real, small file system (tmpfs) to run out of space on.
"""

from __future__ import annotations

import errno
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import optuna
from hydra import compose, initialize_config_dir
from mlflow.tracking import MlflowClient

from aerorom.apps import conf_dir
from aerorom.workflow.tracking.store import open_client

BIN = Path(sys.executable).parent
APP_CONF = Path(__file__).resolve().parent / "tracking_app"
APP = APP_CONF / "app.py"
REDIRECTS = ("MLFLOW_TRACKING_URI", "MLFLOW_REGISTRY_URI", "OPTUNA_STORAGE", "AEROROM_TRACEBACK", "AEROROM_XFOIL")


def clean_env(**extra: str) -> dict[str, str]:
    base = {k: v for k, v in os.environ.items() if k not in REDIRECTS}
    return {**base, "MPLBACKEND": "Agg", **extra}


#: What ``hparams_search=rom_optuna`` searches (conf/hparams_search/rom_optuna.yaml): composed and swept tests check it.
ROM_SEARCH_SPACE = frozenset(
    {
        "model.width",
        "model.depth",
        "model.activation",
        "model.lr",
        "model.weight_decay",
        "model.epochs",
        "model.batch_size",
    }
)


def _default_sigint() -> None:
    # a terminal user's process starts with Ctrl-C at its default (Python turns it into KeyboardInterrupt); a test
    # run started in the background (`nohup ... &`) ignores SIGINT, and its children would inherit that
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def spawn(args: list[str], cwd: Path, **popen: object) -> subprocess.Popen:
    """A process of the project's own commands with a clean environment, no stdin, Ctrl-C at its default and its
    output discarded unless ``popen`` says otherwise (e.g. ``stderr=subprocess.PIPE``, ``start_new_session=True``)."""
    options: dict = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, **popen}
    return subprocess.Popen(
        args, cwd=cwd, env=clean_env(), stdin=subprocess.DEVNULL, preexec_fn=_default_sigint, **options
    )


def cli(app: str, *args: str, cwd: Path, timeout: float = 300, **env: str) -> subprocess.CompletedProcess:
    """``aerorom-<app> args...`` in ``cwd``, run to completion."""
    return subprocess.run(
        [str(BIN / f"aerorom-{app}"), *args],
        cwd=cwd,
        env=clean_env(**env),
        capture_output=True,
        text=True,
        timeout=timeout,
        stdin=subprocess.DEVNULL,
    )


def stop(proc: subprocess.Popen, sig: int | None = signal.SIGINT, timeout: float = 60) -> int:
    """Send ``sig`` (None: already sent) and wait; a process that does not end is killed (no test leaves one)."""
    if sig is not None and proc.poll() is None:
        proc.send_signal(sig)
    try:
        return proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=30)
        raise


def wait_until(condition, what: str, timeout: float = 120, poll: float = 0.3):
    """Poll ``condition()`` until it returns something true; fail naming ``what`` after ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(poll)
    raise AssertionError(f"{what} within {timeout:.0f} s")


# ------------------------------------------------------------------------------------------------ the toy app
def toy_args(root: Path, *overrides: str, multirun: bool = False) -> list[str]:
    """The toy Hydra app's command line, with the project's conf/ on Hydra's search path."""
    return [
        sys.executable,
        str(APP),
        *(["-m"] if multirun else []),
        f"hydra.searchpath=[file://{conf_dir()}]",
        f"paths.root={root}",
        f"hydra.run.dir={root}/outputs/run",
        f"hydra.sweep.dir={root}/multirun",
        *overrides,
    ]


def run_toy(root: Path, *overrides: str, multirun: bool = False, check: bool = True) -> subprocess.CompletedProcess:
    done = subprocess.run(
        toy_args(root, *overrides, multirun=multirun),
        cwd=root,
        env=clean_env(),
        capture_output=True,
        text=True,
        timeout=300,
        stdin=subprocess.DEVNULL,
    )
    if check:
        assert done.returncode == 0, done.stderr[-3000:]
    return done


def start_holding_run(root: Path) -> subprocess.Popen:
    """The toy app in its own process, inside its tracked run for a minute (so it can be stopped there)."""
    return spawn(
        toy_args(root, f"hydra.run.dir={root}/outputs/hold", "toy.sleep_s=0", "+toy.hold_s=60"),
        root,
        stderr=subprocess.PIPE,
        text=True,
    )


def compose_toy(root: Path, *overrides: str):
    """The toy app's config through the compose API (for tracked_run in this process)."""
    with initialize_config_dir(config_dir=str(APP_CONF)):
        return compose("app", overrides=[f"hydra.searchpath=[file://{conf_dir()}]", f"paths.root={root}", *overrides])


def new_store_at(db: Path, template: Path) -> Path:
    """A new MLflow store at ``db``: a copy of ``template``, the session's empty store (the ``empty_store``
    fixture of tests/conftest.py); its folder is created if needed."""
    db.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(template, db)
    return db


def client_for(root: Path) -> MlflowClient:
    """A client on the toy's store, opened as the apps open it (under the store's lock: a test polling a store that
    an app is creating would otherwise race it to MLflow's schema migrations)."""
    return open_client(f"sqlite:///{root}/mlflow.db")


def runs_of(client: MlflowClient, experiment: str):
    exp = client.get_experiment_by_name(experiment)
    assert exp is not None, f"experiment {experiment} was not created"
    return client.search_runs([exp.experiment_id], max_results=1000)


def wait_for_running(client: MlflowClient, experiment: str = "toy", timeout: float = 90):
    """The first RUNNING run of ``experiment`` once it holds (the toy app tags it toy=yes right before its hold):
    a signal sent then reaches the app in its own code, not inside a library call that may swallow a
    KeyboardInterrupt (on a loaded machine the logging before the hold takes seconds)."""

    def holding():
        exp = client.get_experiment_by_name(experiment)
        if exp is None:
            return None
        found = client.search_runs(
            [exp.experiment_id], filter_string="attributes.status = 'RUNNING' and tags.toy = 'yes'"
        )
        return found[0] if found else None

    return wait_until(holding, f"no {experiment} run reached its hold (RUNNING, tagged toy=yes)", timeout, poll=0.5)


# ------------------------------------------------------------------------------------------- sweeps on SQLite
def sweep_args(root: Path, n_trials: int, *extra: str, sweep_dir: str = "", fixed_dir: Path | None = None) -> list[str]:
    """``hparams_search=rom_optuna`` over the toy app, its study in ``<root>/optuna.db`` unless ``extra`` names
    another; one sweep dir per call (``<root>/multirun/<sweep_dir><time>``), or ``fixed_dir`` (a resumed sweep)."""
    where = fixed_dir or f"{root}/multirun/{sweep_dir}${{now:%H-%M-%S-%f}}"
    return [
        sys.executable,
        str(APP),
        "-m",
        f"hydra.searchpath=[file://{conf_dir()}]",
        f"paths.root={root}",
        "hparams_search=rom_optuna",
        f"hydra.sweeper.n_trials={n_trials}",
        f"hydra.sweep.dir={where}",
        *extra,
    ]


def run_sweep(
    root: Path, n_trials: int, *extra: str, check: bool = True, fixed_dir: Path | None = None
) -> subprocess.CompletedProcess:
    done = subprocess.run(
        sweep_args(root, n_trials, *extra, fixed_dir=fixed_dir),
        cwd=root,
        capture_output=True,
        text=True,
        timeout=300,
        env=clean_env(),
        stdin=subprocess.DEVNULL,
    )
    if check:
        assert done.returncode == 0, done.stderr[-3000:]
    return done


def start_sweep(root: Path, n_trials: int, *extra: str, fixed_dir: Path | None = None) -> subprocess.Popen:
    return subprocess.Popen(
        sweep_args(root, n_trials, *extra, fixed_dir=fixed_dir),
        cwd=root,
        env=clean_env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        stdin=subprocess.DEVNULL,
        preexec_fn=_default_sigint,
    )


def study_at(root: Path, name: str = "rom_toy") -> optuna.Study:
    return optuna.load_study(study_name=name, storage=f"sqlite:///{root}/optuna.db")


def completed(study: optuna.Study) -> list[optuna.trial.FrozenTrial]:
    return [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]


def completed_trials_readonly(db: Path) -> int:
    """Poll a sweep's storage without creating its schema (optuna.load_study would race the sweeper to it)."""
    if not db.exists():
        return 0
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as con:
            return con.execute("SELECT count(*) FROM trials WHERE state = 'COMPLETE'").fetchone()[0]
    except sqlite3.OperationalError:  # schema not created yet, or the database is locked for a moment
        return 0


# ------------------------------------------------------------------------- two workers, PostgreSQL, MLflow server
def worker_args(root: Path, name: str, worker: int, n_trials: int, uri: str, *extra: str) -> list[str]:
    """One sweep worker: its own seed (else two seeded samplers propose the same points) and its own sweep dir
    (the multirun's MLflow parent run is found through a file there)."""
    return sweep_args(
        root,
        n_trials,
        f"hydra.sweeper.study_name={name}",
        f"seed={worker}",
        f"tracking.uri={uri}",
        f"tracking.experiment_name={name}",
        f"tracking.sweep_experiment_name={name}",
        *extra,
        sweep_dir=f"{name}-w{worker}-",
    )


def start_workers(root: Path, name: str, n_trials: int, pg, server, *extra: str) -> list[subprocess.Popen]:
    logs = root / "logs"
    logs.mkdir(exist_ok=True)
    procs = []
    for worker in (1, 2):
        out = (logs / f"{name}-w{worker}-{time.monotonic_ns()}.log").open("w")
        procs.append(
            subprocess.Popen(
                worker_args(root, name, worker, n_trials, server.uri, *extra),
                cwd=root,
                env=clean_env(OPTUNA_STORAGE=pg.url("optuna")),
                stdout=out,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
                preexec_fn=_default_sigint,  # CI starts the suite in the background: Ctrl-C would be ignored
            )
        )
        out.close()
    return procs


def wait_all(procs: list[subprocess.Popen], root: Path, timeout: float = 300) -> None:
    deadline = time.monotonic() + timeout
    try:
        for proc in procs:
            proc.wait(timeout=max(deadline - time.monotonic(), 1))
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait(timeout=30)
    logs = "\n".join(p.read_text()[-1500:] for p in sorted((root / "logs").glob("*.log")))
    assert [p.returncode for p in procs] == [0, 0], logs


def prepare_study(pg, server, name: str) -> optuna.Study:
    """What a team does once before starting workers: the study (and its schema) and the MLflow experiment.

    Created up front so that the workers only load them: two processes creating Optuna's tables at the same
    moment can collide on PostgreSQL. The experiment is created on the server, so its artifacts go to the server's
    store (an experiment the apps create gets a local file: artifact location, see aerorom.workflow.tracking.runs).
    """
    MlflowClient(tracking_uri=server.uri).create_experiment(name)
    return optuna.create_study(study_name=name, storage=pg.url("optuna"), direction="minimize")


def sweep_runs(server, name: str):
    client = MlflowClient(tracking_uri=server.uri)
    exp = client.get_experiment_by_name(name)
    runs = client.search_runs([exp.experiment_id], max_results=1000)
    parents = [r for r in runs if r.data.tags.get("stage") == "multirun"]
    children = [r for r in runs if r.data.tags.get("stage") == "toy"]
    return client, parents, children


# ------------------------------------------------------------------------------------------------ a full disk
@contextmanager
def small_disk(path: Path, size: str = "4m") -> Iterator[Path]:
    """A real file system of ``size`` mounted at ``path`` (tmpfs) for the block, unmounted after.

    Mounting needs root, which CI and this project's test machines run as; elsewhere this fails saying so.
    """
    path.mkdir(parents=True, exist_ok=True)
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size},mode=0777", "tmpfs", str(path)], capture_output=True, text=True
    )
    if done.returncode != 0:
        raise RuntimeError(f"cannot mount a {size} tmpfs at {path} (the disk-full tests need root): {done.stderr}")
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", str(path)], check=True, timeout=60)


def fill(fs: Path) -> Path:
    """Fill the file system holding folder ``fs`` to its last byte with one file; returns it (delete it to free)."""
    filler = fs / ".filler"
    fd = os.open(filler, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    try:
        for chunk in (1 << 20, 1 << 16, 1 << 12, 1):
            try:
                while True:
                    os.write(fd, b"\0" * chunk)
            except OSError as exc:
                if exc.errno != errno.ENOSPC:
                    raise
    finally:
        os.close(fd)
    return filler
