"""The study in the MLflow UI: one comparison run per iteration, so every iteration sits side by side in one view.

Stage runs are spread by nature (ROM accuracy on evaluate runs, lap results on simulate runs, one per track).
:func:`log_study` gathers them from the metrics files into the ``study`` experiment:

- a run per experiment of the study (``iteration1`` ... ``iteration4``, ``fixed``, ``drs``, the S1223 wing's
  ``s1223_*`` and the 2026 car's ``aa2026_*``: every experiment with lap metrics files), named after it,
  holding its ROM's accuracy and speed (the evaluate metrics of the model variant it decides with) and its laps:
  the mean over the tracks every experiment drove (``lap_time_s``, ``energy_drag_kj``, ...; param ``mean_over``)
  and each track's (``Montreal/lap_time_s``);
- a child run per track (``iteration3 · Montreal``) with that lap's metrics and the same ROM metrics.

Every run carries the tags ``iteration``, ``track`` (``all`` on the parent), ``model_variant`` and ``controller``.
Re-running replaces the previous study runs of each experiment whose figures or tags changed (they are deleted, not
duplicated) and keeps the others as they are, so the view always shows the metrics files as they are now.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import yaml

from aerorom.io import write_text
from aerorom.workflow.report.tables import BALANCE_SHIFT, LAP_METRICS, ROM_METRICS, StudyResults
from aerorom.workflow.tracking.config import EXPERIMENT_DESCRIPTIONS, TrackingConfig
from aerorom.workflow.tracking.runs import MlflowRun, client_for, experiment_id_for

#: The metrics the side-by-side view is about (README: "The study in the MLflow UI"): the report's, less timings the
#: comparison does not need, and a two-wing car's aero-balance shift (only its laps have it)
ROM_KEYS = tuple(k for k in ROM_METRICS if k != "xfoil_query_ms")
LAP_KEYS = (*(k for k in LAP_METRICS if k != "controller_step_p99_ms"), BALANCE_SHIFT)
STUDY_TAG = "aerorom.study"
#: A parent run's digest of everything its experiment's runs hold (they are rewritten only when it changes)
DIGEST_TAG = "aerorom.study_digest"


#: What an experiment's config selected, beside its lap metrics (``metrics/simulate/<name>/``): written by
#: aerorom-simulate with each lap, read by the report (which composed every experiment's config again before: ~0.25 s
#: each, and conf/experiment was no dependency of the report stage)
SELECTION_FILE = "experiment.yaml"


@dataclass(frozen=True)
class ExperimentInfo:
    """What an experiment of the study selects (its ``conf/experiment/<name>.yaml`` as composed)."""

    iteration: str
    model_variant: str
    controller: str
    decides_with_rom: bool

    @classmethod
    def of(cls, cfg: Any) -> ExperimentInfo:
        """From a composed config (an app's)."""
        controller = str(cfg.controller.kind)
        return cls(
            iteration=str(cfg.iteration),
            model_variant=str(cfg.model.name),
            controller=controller,
            decides_with_rom=cfg.aero.kind == "rom" and controller not in ("fixed", "drs"),
        )

    def save(self, folder: str | os.PathLike) -> Path:
        return write_text(Path(folder) / SELECTION_FILE, yaml.safe_dump(asdict(self), sort_keys=True))

    @classmethod
    def load(cls, folder: str | os.PathLike) -> ExperimentInfo | None:
        """The selection saved in ``folder``; None if there is none (laps written before it was)."""
        path = Path(folder) / SELECTION_FILE
        if not path.is_file():
            return None
        raw, fields = yaml.safe_load(path.read_text()), list(cls.__dataclass_fields__)
        if not isinstance(raw, dict) or sorted(raw) != sorted(fields):
            raise ValueError(f"{path}: malformed experiment selection, expected the keys {fields}")
        return cls(**raw)


def _finite(metrics: Mapping[str, float], keys: tuple[str, ...]) -> dict[str, float]:
    return {k: float(metrics[k]) for k in keys if k in metrics and math.isfinite(float(metrics[k]))}


def log_study(
    results: StudyResults, experiments: Mapping[str, ExperimentInfo], tcfg: TrackingConfig, git_commit: str = "unknown"
) -> None:
    """Write the study's comparison runs (a parent per experiment, a child per track), replacing the previous ones."""
    client, uri = client_for(tcfg)
    experiment_id = experiment_id_for(
        client, tcfg.study_experiment_name, tcfg.artifact_root, EXPERIMENT_DESCRIPTIONS["study_experiment_name"]
    )
    previous = client.search_runs([experiment_id], filter_string=f"tags.`{STUDY_TAG}` = 'true'", max_results=5000)
    # an experiment's runs are kept as they are if what they would hold is unchanged (its digest): an edit that
    # touches two experiments rewrites their 14 runs, not all ~100 (each run is three database transactions)
    unchanged = {r.data.tags.get(DIGEST_TAG): r.info.run_id for r in previous if r.data.tags.get("track") == "all"}
    kept: set[str] = set()

    def finished_run(run_name: str, tags: dict[str, str], metrics: dict[str, float], params: dict | None = None) -> str:
        created = client.create_run(experiment_id, run_name=run_name, tags=tags)
        run = MlflowRun(client, created.info.run_id, experiment_id, uri)
        run.log_metrics(metrics)
        if params:
            run.log_params(params)
        client.set_terminated(run.run_id, "FINISHED")
        return run.run_id

    studied = [name for name in results.experiments if name in experiments]
    # the parents' lap means are over the tracks every experiment drove (the S1223 laps have no sprint), so the
    # iterations compare like for like; each track's own figures are there too
    common = set.intersection(*({t for e, t in results.lap if e == name} for name in studied)) if studied else set()
    for name in studied:
        info = experiments[name]
        rom = _finite(results.rom.get(info.model_variant, {}), ROM_KEYS) if info.decides_with_rom else {}
        laps = {track: results.lap[(name, track)] for track in results.tracks if (name, track) in results.lap}
        base_tags = {
            STUDY_TAG: "true",
            "iteration": info.iteration,
            "model_variant": info.model_variant,
            "controller": info.controller,
            "experiment": name,
            "git_commit": git_commit,
        }
        parent_metrics = dict(rom)
        for key in LAP_KEYS:
            values = [m[key] for t, m in laps.items() if t in common and key in m and math.isfinite(m[key])]
            if values:
                parent_metrics[key] = sum(values) / len(values)  # mean over the same tracks for every iteration
        for track, metrics in laps.items():
            parent_metrics.update({f"{track}/{k}": v for k, v in _finite(metrics, LAP_KEYS).items()})
        parent_metrics["tracks"] = float(len(laps))
        params = {
            "tracks": ",".join(laps),
            "mean_over": ",".join(t for t in laps if t in common),
            "model_variant": info.model_variant,
            "controller": info.controller,
        }
        children = {track: {**rom, **_finite(metrics, LAP_KEYS)} for track, metrics in laps.items()}
        digest = hashlib.sha256(
            json.dumps([name, base_tags, parent_metrics, params, children], sort_keys=True).encode()
        ).hexdigest()
        if digest in unchanged:
            kept.add(unchanged[digest])
            continue
        parent = finished_run(name, {**base_tags, "track": "all", DIGEST_TAG: digest}, parent_metrics, params)
        kept.add(parent)
        for track, metrics in children.items():
            tags = {**base_tags, "track": track, "mlflow.parentRunId": parent}
            kept.add(finished_run(f"{name} · {track}", tags, metrics))
    for old in previous:  # the runs replaced, and those of experiments no longer in the study
        if old.info.run_id not in kept and old.data.tags.get("mlflow.parentRunId") not in kept:
            client.delete_run(old.info.run_id)


def compare_url(ui: str, experiment_id: str, run_ids: list[str]) -> str:
    """The MLflow UI's compare page for these runs (``ui`` e.g. ``http://127.0.0.1:5000``)."""
    runs = ",".join(f'"{r}"' for r in run_ids)
    return f'{ui.rstrip("/")}/#/compare-runs?runs=[{runs}]&experiments=["{experiment_id}"]'


def study_summary(client: Any, tcfg: TrackingConfig) -> tuple[str, list[str]] | None:
    """(experiment id, parent run ids of iteration1..4) of the current study, for the compare URL."""
    found = client.get_experiment_by_name(tcfg.study_experiment_name)
    if found is None:
        return None
    parents = client.search_runs(
        [found.experiment_id], filter_string=f"tags.`{STUDY_TAG}` = 'true' and tags.track = 'all'"
    )
    wanted = [r for r in parents if r.info.run_name.startswith("iteration")]
    return found.experiment_id, [r.info.run_id for r in sorted(wanted, key=lambda r: r.info.run_name)]
