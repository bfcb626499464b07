"""The model registry: a trained PI-ROM logged as an MLflow pyfunc model, registered, and the ``champion`` alias.

Trust model. ``mlflow.pyfunc.load_model`` runs the model's Python code (here: the short model-from-code file
``pyfunc_model.py``, stored with each version, and the installed ``aerorom``), so load models through pyfunc only
from a store you trust. :func:`load_champion_files` is the no-code path: it downloads the champion's model folder
and loads it with ``PIROM.load`` (JSON + NumPy arrays, no pickle), after checking the weights' SHA-256
against the digest the registry recorded when the version was registered.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from mlflow.pyfunc import PythonModel

from aerorom.rom.ensemble import load_model, saved_envelope
from aerorom.rom.query import EnvelopePolicy, input_names
from aerorom.rom.speed import FLAP_SPEED_CASE, SPEED_CASE
from aerorom.workflow.tracking._mlflow_compat import fluent_uri
from aerorom.workflow.tracking.config import CHAMPION_ALIAS, REGISTERED_MODEL, resolve_tracking_uri
from aerorom.workflow.tracking.provenance import in_multirun
from aerorom.workflow.tracking.runs import MlflowRun, NullRun
from aerorom.workflow.tracking.store import open_client

SPEED_INPUTS = EnvelopePolicy.inputs  # a NACA family model's: the study's speed case is its example
OUTSIDE_DEFAULT = EnvelopePolicy._outside  # the served model refuses what PIROM.predict refuses


class PIROMPyfunc(PythonModel):
    """MLflow pyfunc wrapper: DataFrame (alpha_deg, camber, re) -> DataFrame (cl, cd) via ``PIROM.predict``; a
    flapped section's model takes ``flap_deg`` in place of ``camber`` (its :attr:`~EnvelopePolicy.inputs`).

    Queries outside the model's envelope are refused by default, naming the first one; the ``outside`` param
    (``params={"outside": "nan"}``, or ``clip`` / ``extrapolate``) chooses another policy, as in ``PIROM.predict``.
    """

    def load_context(self, context: Any) -> None:
        self.rom = load_model(context.artifacts["pirom"])  # one PIROM folder or a seed ensemble

    def predict(self, context: Any, model_input: pd.DataFrame, params: dict | None = None) -> pd.DataFrame:
        if not isinstance(model_input, pd.DataFrame):
            model_input = pd.DataFrame(model_input)
        inputs = self.rom.inputs
        missing = [c for c in inputs if c not in model_input.columns]
        if missing:
            raise ValueError(f"model input lacks column(s) {missing}; expected columns {list(inputs)}")
        a, c, r = (model_input[k].to_numpy(dtype=float) for k in inputs)
        outside = (params or {}).get("outside", OUTSIDE_DEFAULT)
        cl, cd = self.rom.predict(a, c, r, outside=str(outside))
        return pd.DataFrame(
            {"cl": np.asarray(cl, dtype=float), "cd": np.asarray(cd, dtype=float)}, index=model_input.index
        )


def should_register(policy: str) -> bool:
    """``tracking.register``: ``auto`` registers single runs only, so a sweep's trials never become versions
    (and can never move ``champion``); refit and register the best trial on request with ``register=always``."""
    return policy == "always" or (policy == "auto" and not in_multirun())


def _pyfunc_signature(inputs: tuple[str, ...]) -> Any:
    from mlflow.models import ModelSignature
    from mlflow.types import ColSpec, ParamSchema, ParamSpec, Schema

    return ModelSignature(
        inputs=Schema([ColSpec("double", c) for c in inputs]),
        outputs=Schema([ColSpec("double", "cl"), ColSpec("double", "cd")]),
        params=ParamSchema([ParamSpec("outside", "string", OUTSIDE_DEFAULT)]),
    )


def log_pirom_model(run: MlflowRun | NullRun, rom_dir: str | os.PathLike, *, score: float | None = None) -> str | None:
    """Log ``models/<variant>/`` as a pyfunc model in ``run``, register it, and keep ``champion`` on the best.

    ``score`` (lower is better: the validation objective, never a test metric) is stored on the model version; the
    ``champion`` alias then moves to the version with the lowest score. Returns the registered version (None when
    tracking is off or ``tracking.register`` says not to). The registry name is ``tracking.registered_model``.
    """
    if not isinstance(run, MlflowRun):  # tracking=none
        return None
    score_name, registered_model = "val_objective", run.registered_model
    rom_dir = Path(rom_dir)
    if not rom_dir.is_dir():
        raise FileNotFoundError(f"ROM directory to log does not exist: {rom_dir}")
    if score is not None and not math.isfinite(float(score)):
        raise ValueError(f"model score '{score_name}' must be finite, got {score}")
    import mlflow

    requirements = [f"mlflow=={mlflow.__version__}", "numpy", "pandas", "torch", "aerorom"]
    # An explicit requirement list avoids MLflow's slow import-probing subprocess.
    with fluent_uri(run.tracking_uri):
        info = _log_pyfunc_into(run, rom_dir, requirements)
        if not should_register(run.register_policy):
            return None
        version = mlflow.register_model(info.model_uri, registered_model)
    tags = {"variant": rom_dir.name, "source_run": run.run_id, STATE_DIGEST_TAG: _state_digest(rom_dir)}
    if score is not None:
        tags.update({"score_name": score_name, "score": repr(float(score))})
    for key, value in tags.items():
        run.client.set_model_version_tag(registered_model, version.version, key, value)
    if score is not None:
        promote_champion(run.client, registered_model, score_name)
    return str(version.version)


def _log_pyfunc_into(run: MlflowRun, rom_dir: Path, requirements: list[str]) -> Any:
    """``mlflow.pyfunc.log_model`` needs the fluent active run: attach to ours without ending it afterwards."""
    import mlflow

    def log() -> Any:
        # the study's speed query, moved into the model's envelope: MLflow checks the example by predicting it,
        # and outside the envelope the model refuses by default (a warning in every training run of the paper
        # models, whose envelope ends at Re 8e5)
        envelope = saved_envelope(rom_dir)
        inputs = input_names(envelope)
        case: dict[str, float] = FLAP_SPEED_CASE if inputs != SPEED_INPUTS else SPEED_CASE  # type: ignore[assignment]
        example = pd.DataFrame({k: [min(max(float(case[k]), envelope[k][0]), envelope[k][1])] for k in inputs})
        return mlflow.pyfunc.log_model(
            name="pirom",
            python_model=str(Path(__file__).with_name("pyfunc_model.py")),  # model from code: no pickle
            artifacts={"pirom": str(rom_dir)},
            signature=_pyfunc_signature(inputs),
            input_example=example,
            pip_requirements=requirements,
        )

    active = mlflow.active_run()
    if active is not None and active.info.run_id == run.run_id:
        return log()
    mlflow.start_run(run_id=run.run_id, nested=active is not None)
    try:
        return log()
    finally:
        # end_run marks the run FINISHED; tracked_run owns the status, so put it back to RUNNING
        mlflow.end_run()
        run.client.update_run(run.run_id, status="RUNNING")


def promote_champion(
    client: Any, registered_model: str = REGISTERED_MODEL, score_name: str = "val_objective"
) -> str | None:
    """Point the ``champion`` alias at the version with the lowest ``score`` tag; returns that version."""
    scored = [  # (score, -version): ties go to the newest version
        (float(tags["score"]), -int(version.version))
        for version in client.search_model_versions(f"name='{registered_model}'")
        if (tags := version.tags or {}).get("score_name") == score_name and "score" in tags
    ]
    if not scored:
        return None
    champion = str(-min(scored)[1])
    client.set_registered_model_alias(registered_model, CHAMPION_ALIAS, champion)
    return champion


#: Model-version tag holding the SHA-256 of the version's weights (``weights.npz``), as its meta.json records it.
STATE_DIGEST_TAG = "state_sha256"


def _state_digest(rom_dir: Path) -> str:
    """A PIROM's weight digest (from its meta.json), or for a seed ensemble the SHA-256 of its manifest, which
    lists every member's weight digest."""
    import hashlib
    import json

    manifest = rom_dir / "ensemble.json"
    if manifest.is_file():
        return hashlib.sha256(manifest.read_bytes()).hexdigest()
    return str(json.loads((rom_dir / "meta.json").read_text()).get("state_sha256", "none"))


def load_champion_files(tracking_uri: str, registered_model: str = REGISTERED_MODEL, dest: str | None = None) -> Any:
    """The ``champion`` as a ``PIROM`` loaded from its files, running none of the artifact's code.

    The weights' digest must equal the one recorded on the model version at registration; a mismatch (a replaced
    or tampered artifact) raises ``ValueError``.
    """
    import tempfile

    import mlflow

    uri = resolve_tracking_uri(tracking_uri)
    client = open_client(uri)
    version = client.get_model_version_by_alias(registered_model, CHAMPION_ALIAS)
    recorded = (version.tags or {}).get(STATE_DIGEST_TAG)
    target = dest or tempfile.mkdtemp(prefix="aerorom-champion-")
    model_uri = f"models:/{registered_model}/{version.version}"
    with fluent_uri(uri):
        local = Path(mlflow.artifacts.download_artifacts(artifact_uri=model_uri, dst_path=target))
    ensembles = [p.parent for p in local.rglob("ensemble.json")]
    folders = ensembles or [p.parent for p in local.rglob("meta.json")]
    if len(folders) != 1:
        raise ValueError(f"model version {version.version} of {registered_model} holds {len(folders)} PI-ROM folders")
    found = _state_digest(folders[0])
    if recorded is None or found != recorded:
        raise ValueError(
            f"model version {version.version} of {registered_model}: the weights' digest {found} "
            f"does not match the registered {recorded}; the artifact was replaced after registration"
        )
    return load_model(folders[0])  # PIROM.load verifies each weights.npz against its meta.json's digest too


def load_champion(tracking_uri: str, registered_model: str = REGISTERED_MODEL) -> Any:
    """The ``champion`` model as an MLflow pyfunc (predict(DataFrame[alpha_deg, camber, re]) -> cl, cd)."""
    import mlflow

    with fluent_uri(resolve_tracking_uri(tracking_uri)):
        return mlflow.pyfunc.load_model(f"models:/{registered_model}@{CHAMPION_ALIAS}")
