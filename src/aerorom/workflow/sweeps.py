"""Optuna sweeps that resume as a user expects: a resumed or shared study continues its search, and a sweep that
died leaves nothing RUNNING behind.

Hydra's Optuna sweeper builds its sampler from the config (``hydra.sweeper.sampler``); the project's sweeps use
:class:`ResumableTPESampler` there. Three faults of a plain seeded ``TPESampler`` on a persistent study are fixed:

- *Resume replays the start.* The seeded sampler draws its random start-up points from the same stream on every
  invocation, so running the same command again proposes the first trials again (same parameters, same value).
  The stream is re-seeded from ``seed`` and the number of trials the study already holds: still deterministic for
  a given study state, but a continuation, not a replay; two workers starting on one study at different moments
  draw different points.
- *Interrupted trials stay RUNNING.* Every trial records the host and process that asked for it, first thing; when
  a sweep starts, trials of this host whose process has ended are marked FAIL (Ctrl-C, ``kill -9``, a crash), and
  so are trials interrupted before their owner was written (no owner seconds after their start).
- *A changed search space* made Optuna fail deep inside with a raw message and left one more trial RUNNING. It is
  now refused up front, naming the parameter, its old and new ranges and the two ways out.

Hydra's Optuna sweeper numbers a sweep's jobs from 0 on every invocation; a sweep resumed into the same
``hydra.sweep.dir`` would write its first trials over the earlier trials' folders. The job folder
(``hydra.sweep.subdir`` in conf/config.yaml) is therefore claimed with ``io.claim_numbered_folder``: the job's
number, or the next one that no folder has yet.
"""

from __future__ import annotations

import datetime
import os
import socket
from typing import Any

import optuna
from optuna.distributions import BaseDistribution
from optuna.samplers import TPESampler
from optuna.trial import FrozenTrial, TrialState

from aerorom import io

HOST_ATTR = "aerorom.host"
PID_ATTR = "aerorom.pid"
#: A RUNNING trial with no owner this long after its start was interrupted before its owner was written [s].
UNOWNED_GRACE_S = 5.0


class SearchSpaceChanged(ValueError):
    """A resumed study is asked to search a parameter over a different range or kind than before."""


def fail_orphaned_trials(study: optuna.Study, unowned_after_s: float = UNOWNED_GRACE_S) -> list[int]:
    """Mark FAIL the RUNNING trials of this host whose asking process no longer exists, and RUNNING trials of any
    host that never got an owner within ``unowned_after_s`` seconds of their start; returns their numbers."""
    host, failed = socket.gethostname(), []
    now = datetime.datetime.now()
    for trial in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        attrs = trial.system_attrs
        if HOST_ATTR not in attrs or PID_ATTR not in attrs:
            # the owner is written milliseconds after the trial is created; without one long after, the process
            # was stopped in between (Optuna stores times in local time)
            started = trial.datetime_start
            if started is None or (now - started).total_seconds() < unowned_after_s:
                continue
        elif attrs.get(HOST_ATTR) != host or not str(attrs.get(PID_ATTR, "")).isdigit():
            continue
        else:
            pid = int(attrs[PID_ATTR])
            if pid == os.getpid() or io.pid_alive(pid):
                continue
        try:
            # no public call closes another process's trial
            study._storage.set_trial_state_values(trial._trial_id, TrialState.FAIL)
        except optuna.exceptions.UpdateFinishedTrialError:
            continue  # another worker starting at the same moment closed it first
        failed.append(trial.number)
    return failed


class ResumableTPESampler(TPESampler):
    """``TPESampler`` that continues (rather than replays) a persistent study; see the module docstring."""

    def __init__(self, *, seed: int | None = None, **kwargs: Any) -> None:
        super().__init__(seed=seed, **kwargs)
        self._base_seed = seed
        self._joined = False

    def _join(self, study: optuna.Study) -> None:
        """First trial of this process: close orphans, then continue the random stream after the study's trials."""
        self._joined = True
        fail_orphaned_trials(study)
        earlier = len(study.get_trials(deepcopy=False)) - 1  # the trial being created is already stored
        if self._base_seed is not None and earlier > 0:
            # what TPESampler.reseed_rng does, with a seed instead of fresh entropy (its own and its start-up
            # RandomSampler's stream), so the same study state gives the same continuation
            seed = (self._base_seed * 1_000_003 + earlier) % (2**32)
            self._rng.rng.seed(seed)
            self._random_sampler._rng.rng.seed(seed)

    def before_trial(self, study: optuna.Study, trial: FrozenTrial) -> None:
        # the owner first, before anything slow (joining queries every trial): a Ctrl-C between the trial's
        # creation and these writes leaves a RUNNING trial nobody can attribute (see fail_orphaned_trials)
        study._storage.set_trial_system_attr(trial._trial_id, HOST_ATTR, socket.gethostname())
        study._storage.set_trial_system_attr(trial._trial_id, PID_ATTR, str(os.getpid()))
        if not self._joined:
            self._join(study)
        super().before_trial(study, trial)

    def sample_independent(
        self, study: optuna.Study, trial: FrozenTrial, param_name: str, param_distribution: BaseDistribution
    ) -> Any:
        for done in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
            before = done.distributions.get(param_name)
            if before is not None and before != param_distribution:
                study._storage.set_trial_state_values(trial._trial_id, TrialState.FAIL)
                raise SearchSpaceChanged(
                    f"study '{study.study_name}' searched {param_name} over {before} and is now asked for "
                    f"{param_distribution}: keep the old search space to resume it, or start a new study "
                    f"(hydra.sweeper.study_name=<new name>)"
                )
        return super().sample_independent(study, trial, param_name, param_distribution)
