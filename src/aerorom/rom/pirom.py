"""PIROM: physics baseline + residual network, the object the control loop calls.

Inference needs NumPy only (``forward.Network``): a model folder holds ``meta.json`` (configuration, scalers,
physics, envelope, metrics and the weights' SHA-256) and ``weights.npz`` (the network state, plain arrays).
"""

from __future__ import annotations

import hashlib
import json
import os
import time
import zipfile
from collections.abc import Iterable, Mapping
from io import BytesIO
from pathlib import Path

import numpy as np

from aerorom import io
from aerorom.rom.baseline import PhysicsBaseline
from aerorom.rom.config import as_model_config
from aerorom.rom.features import branch_columns, feature_names
from aerorom.rom.forward import Network, predict, predict_one
from aerorom.rom.query import EnvelopePolicy, as_envelope

STATE_FILE = "weights.npz"
META_FILE = "meta.json"
FORMAT_VERSION = 2
META_KEYS = ("format_version", "config", "physics", "envelope", "has_network", "state_sha256")
# A model folder is replaced whole by a concurrent save (io.atomic_folder): a reader that finds a file gone from the
# folder it opened retries on the new one this many times before it reports the file missing.
READ_ATTEMPTS = 5


class ResidualModel(EnvelopePolicy):
    """The prediction paths of a PIROM and of a seed ensemble: ``network`` (None: physics only) on the
    ``baselines`` of the members, the members' mean."""

    network: Network | None
    baselines: list[PhysicsBaseline]
    positive_drag: bool

    def _predict_checked(self, a: np.ndarray, c: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        cl, cd = predict(self.network, self.baselines, self.positive_drag, a.ravel(), c.ravel(), r.ravel())
        return cl.reshape(a.shape), cd.reshape(a.shape)

    def _predict_valid(self, alpha_deg: float, camber: float, re: float) -> tuple[float, float]:
        return predict_one(self.network, self.baselines, self.positive_drag, alpha_deg, camber, re)


class PIROM(ResidualModel):
    """Predict 2D CL, CD from angle of attack [deg], camber [fraction of chord] (or, a flapped section's model, flap
    deflection [deg]) and Reynolds number [-].

    ``state``: the network's weights as NumPy arrays keyed as ``ResidualNetwork.state_dict()`` (None: the physics
    baseline alone); ``scalers``: the feature and target standardisation of ``features.fit_scalers``. A ValueError
    names a key of ``config`` or ``scalers`` that contradicts the weights.
    """

    def __init__(
        self,
        config: dict,
        physics: PhysicsBaseline,
        envelope: dict,
        scalers: dict | None = None,
        state: dict[str, np.ndarray] | None = None,
        metrics: dict | None = None,
    ):
        for key, value, kind in (("config", config, Mapping), ("metrics", metrics, (Mapping, type(None)))):
            if not isinstance(value, kind):
                raise ValueError(f"{key} must be a mapping, got {type(value).__name__}")
        self.config = dict(config)
        self.physics = physics
        self.baselines = [physics]
        self._set_envelope(as_envelope(envelope))
        if physics.shape != self.inputs[1]:
            raise ValueError(f"the physics baseline's shape {physics.shape} is not the envelope's {self.inputs[1]}")
        self.scalers = scalers
        self.state = None if state is None else {k: np.asarray(v, dtype=np.float64) for k, v in state.items()}
        self.metrics = dict(metrics or {})
        self.positive_drag = bool(self.config.get("positive_drag", False))
        self.network = None
        if self.state is not None:
            check_network(self.config, scalers, self.state)
            self.network = Network([(self.config, scalers, self.state)])  # type: ignore[list-item]

    @property
    def name(self) -> str:
        return str(self.config.get("name", "pirom"))

    def save(self, directory: str | os.PathLike) -> Path:
        """Write the model folder (``weights.npz`` + ``meta.json``) as one unit.

        Both files go into a new folder beside ``directory``, which then replaces it (``io.atomic_folder``), so a
        reader sees the old model or the new one, never a mix; ``meta.json`` records the weights' SHA-256, which
        :meth:`load` verifies. The same weights give the same bytes (DVC sees no change).
        """
        directory = Path(directory)
        weights = npz_bytes(self.state or {})
        meta = {
            "format_version": FORMAT_VERSION,
            "config": self.config,
            "physics": self.physics.to_dict(),
            "scalers": self.scalers,
            "envelope": {k: list(v) for k, v in self.envelope.items()},
            "metrics": self.metrics,
            "has_network": self.state is not None,
            "state_sha256": hashlib.sha256(weights).hexdigest(),
        }
        with io.atomic_folder(directory) as work:
            (work / STATE_FILE).write_bytes(weights)
            io.write_json(work / META_FILE, meta)
        return directory

    @classmethod
    def load(cls, directory: str | os.PathLike) -> PIROM:
        """The model saved in ``directory``; a FileNotFoundError or ValueError names the file (and key) at fault."""
        directory = Path(directory)
        files = read_folder(directory, {"": (META_FILE, STATE_FILE)})
        return cls.from_bytes(directory, files[META_FILE], files[STATE_FILE])

    @classmethod
    def from_bytes(cls, directory: Path, meta_bytes: bytes, weights: bytes) -> PIROM:
        """The model of one folder's two files as read (``directory`` only names them in errors)."""
        meta_path = directory / META_FILE
        meta = parse_json(meta_path, meta_bytes, META_KEYS)
        if meta["format_version"] != FORMAT_VERSION:
            raise ValueError(
                f"{meta_path}: format_version {meta['format_version']} unsupported (want {FORMAT_VERSION}); "
                f"retrain the model with aerorom-train"
            )
        if hashlib.sha256(weights).hexdigest() != meta["state_sha256"]:
            raise ValueError(
                f"model folder {directory} is inconsistent: {STATE_FILE} does not match the digest in {META_FILE} "
                f"(an interrupted save or a replaced file); retrain it with aerorom-train"
            )
        try:
            with np.load(BytesIO(weights), allow_pickle=False) as archive:
                state = {key: archive[key] for key in archive.files}
        except (OSError, ValueError, zipfile.BadZipFile) as exc:
            raise ValueError(f"cannot read model state {directory / STATE_FILE}: {exc}") from None
        try:
            return cls(
                meta["config"],
                PhysicsBaseline.from_dict(meta["physics"]),
                meta["envelope"],
                scalers=meta.get("scalers"),
                state=state if meta["has_network"] else None,
                metrics=meta.get("metrics"),
            )
        except (ValueError, TypeError, KeyError, AttributeError) as exc:
            raise ValueError(f"{meta_path}: {exc}") from None


def check_network(config: dict, scalers: object, state: dict[str, np.ndarray]) -> None:
    """A ValueError naming the key of ``config`` (a ``ModelConfig`` as a dict) or ``scalers`` that does not fit
    ``state``, the weights, or that the weights do not fit."""
    cfg = as_model_config(config)  # a ConfigError names the key
    names = feature_names(cfg.inputs, cfg.lift_input, cfg.lift_cl_phys)
    if not isinstance(scalers, dict):
        raise ValueError(f"scalers must be a mapping (feature_names, feature_mean, ...), got {type(scalers).__name__}")
    for key, size in (("feature_mean", len(names)), ("feature_std", len(names)), ("target_mean", 2), ("target_std", 2)):
        values = scalers.get(key)
        if not (isinstance(values, list) and len(values) == size and all(isinstance(v, (int, float)) for v in values)):
            raise ValueError(f"scalers.{key} must be a list of {size} numbers, got {values!r:.80}")
        if key.endswith("std") and not all(v > 0 for v in values):
            raise ValueError(f"scalers.{key} must be positive, got {values}")
    if scalers.get("feature_names") != names:
        got = scalers.get("feature_names")
        raise ValueError(f"scalers.feature_names {got!r} do not match the config's inputs {names}")
    lift, drag, re_column = branch_columns(names, cfg.re_coupling, cfg.lift_cl_phys, cfg.lift_input)
    n_out = 1 if re_column is None else 2
    # nn.Sequential indices of network.make_branch: (Linear, activation) x depth, Linear x linear_layers, output
    indices = [2 * i for i in range(cfg.depth)] + [2 * cfg.depth + i for i in range(cfg.linear_layers + 1)]
    expected = {f"{p}.{i}.{kind}" for p in ("lift", "drag") for i in indices for kind in ("weight", "bias")}
    if set(state) != expected:
        raise ValueError(
            f"config.depth {cfg.depth} / config.linear_layers {cfg.linear_layers} contradict the weights: expected "
            f"layers {sorted(expected)}, the weights have {sorted(state)}"
        )
    for prefix, columns in (("lift", lift), ("drag", drag)):
        sizes = [len(columns)] + [cfg.width] * len(indices[:-1]) + [n_out]
        for j, index in enumerate(indices):
            for kind, want in (("weight", (sizes[j + 1], sizes[j])), ("bias", (sizes[j + 1],))):
                got = state[f"{prefix}.{index}.{kind}"].shape
                if got != want:
                    setting = f"inputs {names}" if j == 0 and got[1:] != want[1:] else f"width {cfg.width}"
                    if j == len(indices) - 1 and got[0] != want[0]:
                        setting = f"re_coupling {cfg.re_coupling!r}"
                    raise ValueError(
                        f"config.{setting} contradicts the weights: {prefix}.{index}.{kind} has shape {got}, "
                        f"the config gives {want}"
                    )
    for key, value in state.items():
        if not np.isfinite(value).all():
            raise ValueError(f"weights {key} hold non-finite values")


def npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    """An ``.npz`` archive of ``arrays`` (float64, sorted keys, fixed time stamps): the same arrays give the same
    bytes (``np.savez`` stamps each member with the current time)."""
    buffer = BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for key in sorted(arrays):
            info = zipfile.ZipInfo(f"{key}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            with archive.open(info, "w") as member:
                np.lib.format.write_array(member, np.ascontiguousarray(arrays[key], dtype=np.float64))
    return buffer.getvalue()


def parse_json(path: Path, raw: bytes, required: Iterable[str]) -> dict:
    """The JSON object in ``raw`` (read from ``path``), with its ``required`` keys; a ValueError names the file."""
    try:
        obj = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise ValueError(f"malformed {path}: not a text (JSON) file") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"malformed {path} at line {exc.lineno}: {exc.msg}") from None
    if not isinstance(obj, dict):
        raise ValueError(f"malformed {path}: expected a JSON object, got {type(obj).__name__}")
    missing = sorted(set(required) - set(obj))
    if missing:
        raise ValueError(f"malformed {path}: missing keys {missing}")
    return obj


def read_folder(directory: Path, files: dict[str, tuple[str, ...]]) -> dict[str, bytes]:
    """The bytes of the ``files`` of a model folder, all read from one version of it.

    ``files`` maps a sub-folder (``""`` for ``directory`` itself) to the names to read there; the result is keyed
    by each file's path relative to ``directory``. Every file is read relative to the folder opened once, so a
    concurrent save (which swaps in a new folder) cannot mix two versions; if the old version's files are deleted
    while they are read, the read starts again on the new one.
    """
    for attempt in range(READ_ATTEMPTS):
        try:
            return _read_once(directory, files)
        except FileNotFoundError as exc:
            if attempt == READ_ATTEMPTS - 1:
                raise FileNotFoundError(
                    f"PIROM model file missing: {directory / exc.filename} (run aerorom-train for this model)"
                ) from None
            time.sleep(0.001 * (attempt + 1))  # a save's swap without renameat2 leaves a moment with no folder
    raise AssertionError("unreachable")


def _read_once(directory: Path, files: dict[str, tuple[str, ...]]) -> dict[str, bytes]:
    out = {}
    try:
        root = os.open(directory, os.O_RDONLY | os.O_DIRECTORY)
    except FileNotFoundError:
        raise FileNotFoundError(None, None, META_FILE) from None
    try:
        for sub, names in files.items():
            for name in names:
                path = os.path.join(sub, name)
                try:
                    handle = os.open(path, os.O_RDONLY, dir_fd=root)  # relative to the folder opened: one version
                except FileNotFoundError:
                    raise FileNotFoundError(None, None, path) from None
                with os.fdopen(handle, "rb") as f:
                    out[path] = f.read()
    finally:
        os.close(root)
    return out
