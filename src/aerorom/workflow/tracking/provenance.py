"""Provenance of a run: git commit, dataset hash, the tags users filter on, and where in a Hydra job it runs."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from aerorom.workflow.tracking.config import PARENT_RUN_FILE


def git_commit() -> str:
    """The commit the code runs at (``+dirty`` if the tree has changes); ``unknown`` outside a git checkout."""
    where = Path(__file__).resolve().parent

    def git(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run(["git", *args], cwd=where, capture_output=True, text=True, timeout=10)

    try:
        sha = git("rev-parse", "HEAD")
        if sha.returncode != 0:
            return "unknown"
        dirty = git("status", "--porcelain", "--untracked-files=no")
        return sha.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def dataset_hash(processed_dir: str | os.PathLike) -> str:
    """SHA-256 (first 16 hex digits) over the names and bytes of the processed dataset's CSV files.

    The same data gives the same hash on any machine, so runs trained on different data are told apart.
    Returns ``none`` when the dataset has not been prepared yet (e.g. the data stage itself).
    """
    folder = Path(processed_dir)
    files = sorted(folder.glob("*.csv")) if folder.is_dir() else []
    if not files:
        return "none"
    digest = hashlib.sha256()
    for path in files:
        digest.update(path.name.encode())
        digest.update(b"\0")
        with path.open("rb") as handle:
            for block in iter(lambda: handle.read(1 << 20), b""):
                digest.update(block)
    return digest.hexdigest()[:16]


def run_tags(cfg: DictConfig, stage: str) -> dict[str, str]:
    """The tags every run carries, so the MLflow UI can filter and group by them."""
    dataset = cfg.get("dataset") if isinstance(cfg, DictConfig) else None  # else the Hydra choice of the group
    name = str(dataset.name) if isinstance(dataset, DictConfig) and dataset.get("name") else _hydra_choice("dataset")
    processed_root = OmegaConf.select(cfg, "paths.processed_dir", default=None)
    data_hash = dataset_hash(Path(processed_root) / name) if processed_root and name else "none"
    commit = git_commit()
    return {
        "experiment": str(cfg.get("experiment_name", "default")),
        "iteration": str(cfg.get("iteration", "none")),
        "stage": stage,
        "git_commit": commit,
        "mlflow.source.git.commit": commit.removesuffix("+dirty"),
        "dataset": str(name or "none"),
        "dataset_hash": data_hash,
        "model_variant": str(OmegaConf.select(cfg, "model.name", default="none")),
        "seed": str(cfg.get("seed", "none")),
        # what a lap ran on and with (the UI groups and filters by these); "none" outside the lap stages
        "track": str(OmegaConf.select(cfg, "track.name", default="none")) if stage == "simulate" else "none",
        "controller": str(OmegaConf.select(cfg, "controller.kind", default="none")) if stage == "simulate" else "none",
    }


def readable_run_name(tags: dict[str, str]) -> str:
    """``train · iteration2``, ``simulate · iteration3 · Montreal``: what the run is, legible in the UI's list."""
    what = tags["model_variant"] if tags["stage"] in ("train", "evaluate") else tags["experiment"]
    parts = [tags["stage"], what] + ([tags["track"]] if tags.get("track", "none") != "none" else [])
    if tags["stage"] in ("data", "prepare"):
        parts = [tags["stage"], tags["dataset"]]
    return " · ".join(parts)


def in_multirun() -> bool:
    """True inside a Hydra multirun job (a sweep's trial or one job of ``-m``)."""
    return _sweep_dir_of_job() is not None


# --------------------------------------------------------------------------------------------------------------
# Hydra context


def _hydra_config() -> Any | None:
    try:
        from hydra.core.hydra_config import HydraConfig

        return HydraConfig.get() if HydraConfig.initialized() else None
    except Exception:
        return None


def _hydra_choice(group: str) -> str | None:
    hydra_cfg = _hydra_config()
    choice = hydra_cfg.runtime.choices.get(group) if hydra_cfg is not None else None
    return str(choice) if choice else None


def _sweep_dir_of_job() -> Path | None:
    """The sweep directory when this process runs a Hydra multirun job, else None."""
    hydra_cfg = _hydra_config()
    try:
        from hydra.types import RunMode

        if hydra_cfg is None or hydra_cfg.mode != RunMode.MULTIRUN:
            return None
        return Path(str(hydra_cfg.sweep.dir)).resolve()
    except Exception:
        return None


def job_label() -> str | None:
    """The job's override string (``hydra.job.override_dirname``), None outside a Hydra job or without overrides."""
    hydra_cfg = _hydra_config()
    try:
        label = hydra_cfg.job.override_dirname if hydra_cfg is not None else None
    except Exception:
        return None
    return str(label) if label else None


def parent_run_of_job() -> dict[str, str] | None:
    """``{"run_id", "experiment_id", "uri"}`` of the multirun parent, or None for a single run."""
    sweep_dir = _sweep_dir_of_job()
    if sweep_dir is not None and (sweep_dir / PARENT_RUN_FILE).is_file():
        return json.loads((sweep_dir / PARENT_RUN_FILE).read_text())
    return None
