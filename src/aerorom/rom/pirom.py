"""PIROM: physics baseline + residual network, the object the control loop calls.

Inference is pure NumPy (``forward.NumpyForward``); torch is only used to read the saved state dict.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from pathlib import Path

import numpy as np

from aerorom import io
from aerorom.rom.baseline import PhysicsBaseline
from aerorom.rom.features import branch_columns, feature_names
from aerorom.rom.forward import NumpyForward, check_batch_dtype
from aerorom.rom.forward import warm_up as warm_up_batch
from aerorom.rom.query import EnvelopePolicy, as_envelope

STATE_FILE = "pirom.pt"
META_FILE = "meta.json"
FORMAT_VERSION = 1
# Array queries up to this many go through the scalar path one by one (~4 us each) instead of a batch pass.
SCALAR_LOOP_MAX = 6
# Scalar queries that end load's warm-up (see warm_up): with 3, the 3rd-5th query after load still took ~2x a
# steady one (Python specialising the path's bytecode); 20 cost ~0.1-0.2 ms of a load of ~1.5 s
WARM_UP_QUERIES = 20


class PIROM(EnvelopePolicy):
    """Predict 2D CL, CD from angle of attack [deg], camber [fraction of chord] and Reynolds number.

    ``predict``, ``coefficients`` and ``in_envelope`` (with the out-of-envelope policy) come from
    :class:`~aerorom.rom.query.EnvelopePolicy`.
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
        self.config = dict(config)
        self.physics = physics
        self._set_envelope(as_envelope(envelope))
        self.scalers = scalers
        self.state = state
        self.metrics = dict(metrics or {})
        self.positive_drag = bool(self.config.get("positive_drag", False))
        self.forward: NumpyForward | None = None
        if state is not None:
            lift_cl_phys = bool(self.config.get("lift_cl_phys", False))  # absent in models saved before the key
            names = feature_names(self.config["inputs"], self.config["lift_input"], lift_cl_phys)
            if scalers is None or list(scalers["feature_names"]) != names:
                raise ValueError(f"scalers do not match the model inputs {names}")
            lift_cols, drag_cols, re_col = branch_columns(
                names, self.config.get("re_coupling", "input"), lift_cl_phys, bool(self.config["lift_input"])
            )
            self.forward = NumpyForward(
                state, scalers, lift_cols, drag_cols, self.config["depth"], self.config["activation"], re_col
            )
        # the single query's one compiled call (physics + network + residuals, kernels.Point)
        self._point = (
            None if self.forward is None else self.forward.single_query.with_model(physics, self.positive_drag)
        )
        if self._point is not None:  # the instance's _predict_valid is the call itself: no Python frame (~0.1 us)
            self._predict_valid = self._point  # type: ignore[method-assign]

    @property
    def name(self) -> str:
        return str(self.config.get("name", "pirom"))

    @property
    def batch_dtype(self) -> str:
        """The batch path's arithmetic (``predict`` on arrays of more than a few queries): ``"float64"`` (the
        default: equal to the single query to ~1e-15) or ``"float32"`` (about twice as fast; ~1e-6 relative,
        the bound tests/rom/test_forward.py states). Single queries are float64 either way."""
        return "float64" if self.forward is None else self.forward.stacked.dtype.name

    @batch_dtype.setter
    def batch_dtype(self, dtype: str) -> None:
        if self.forward is not None:
            self.forward.use_batch_dtype(check_batch_dtype(dtype))

    # ---------------------------------------------------------------------------------------------- prediction
    def _predict_checked(self, a: np.ndarray, c: np.ndarray, r: np.ndarray):
        shape = a.shape
        a, c, r = a.ravel(), c.ravel(), r.ravel()
        if a.size <= SCALAR_LOOP_MAX:  # a batch pass has ~30 us of fixed cost
            pairs = [self._predict_valid(*q) for q in zip(a.tolist(), c.tolist(), r.tolist())]  # checked above
            return np.array([p[0] for p in pairs]).reshape(shape), np.array([p[1] for p in pairs]).reshape(shape)
        if self.forward is None:
            cl, cd = self.physics.predict(a, c, r)
        else:  # physics, features, network and residuals fused chunk by chunk (bounded memory)
            cl, cd = self.forward.stacked.predict(a, c, r, self.physics, self.positive_drag)
        return cl.reshape(shape), cd.reshape(shape)

    def _predict_valid(self, alpha_deg: float, camber: float, re: float) -> tuple[float, float]:
        """(CL, CD) of one plausible float query (the control loop's path): one compiled call for the physics, the
        network and the residuals (``kernels.Point``; the instance attribute replaces this method then)."""
        if self._point is None:
            return self.physics.predict_scalar(alpha_deg, camber, re)
        return self._point(alpha_deg, camber, re)

    # ---------------------------------------------------------------------------------------------- persistence
    def meta(self) -> dict:
        return {
            "format_version": FORMAT_VERSION,
            "config": self.config,
            "physics": self.physics.to_dict(),
            "scalers": self.scalers,
            "envelope": {k: list(v) for k, v in self.envelope.items()},
            "metrics": self.metrics,
            "has_network": self.state is not None,
        }

    def save(self, directory: str | os.PathLike) -> Path:
        """Write the model folder (``pirom.pt`` + ``meta.json``) as one unit.

        Both files go into a new folder beside ``directory``, which then replaces it, so a crash leaves either the
        old model or the new one, never new weights beside old metadata; ``meta.json`` also records the weights'
        SHA-256, which :meth:`load` verifies. The state is written through a file handle: torch then names the
        archive's records the same every time, so the same weights give the same bytes (DVC sees no change).
        """
        import torch  # only needed to write the state in torch's format

        directory = Path(directory)
        with io.atomic_folder(directory) as work:
            state = {k: torch.from_numpy(np.array(v)) for k, v in (self.state or {}).items()}
            with (work / STATE_FILE).open("wb") as handle:
                torch.save(state, handle)
            meta = self.meta()
            meta["state_sha256"] = _sha256(work / STATE_FILE)
            io.write_json(work / META_FILE, meta)
        return directory

    @classmethod
    def load(cls, directory) -> PIROM:
        import torch  # reads the state dict only; prediction never calls torch

        directory = Path(directory)
        meta_path, state_path = directory / META_FILE, directory / STATE_FILE
        for path in (meta_path, state_path):
            if not path.is_file():
                raise FileNotFoundError(f"PIROM model file missing: {path} (run aerorom-train for this model)")
        try:
            meta = json.loads(meta_path.read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            raise ValueError(f"malformed {meta_path} at line {exc.lineno}: {exc.msg}") from None
        except UnicodeDecodeError:
            raise ValueError(f"malformed {meta_path}: not a text (JSON) file") from None
        if not isinstance(meta, dict):
            raise ValueError(f"malformed {meta_path}: expected a JSON object, got {type(meta).__name__}")
        missing = {"format_version", "config", "physics", "envelope", "has_network"} - set(meta)
        if missing:
            raise ValueError(f"malformed {meta_path}: missing keys {sorted(missing)}")
        if meta["format_version"] != FORMAT_VERSION:
            raise ValueError(
                f"{meta_path}: format_version {meta['format_version']} unsupported (want {FORMAT_VERSION})"
            )
        recorded = meta.get("state_sha256")  # absent in models saved before the digest was introduced
        if recorded is not None and recorded != _sha256(state_path):
            raise ValueError(
                f"model folder {directory} is inconsistent: {STATE_FILE} does not match the digest in {META_FILE} "
                f"(an interrupted save or a replaced file); retrain it with aerorom-train"
            )
        try:
            raw = torch.load(state_path, map_location="cpu", weights_only=True)
        except Exception as exc:  # torch raises several types for a corrupt file
            raise ValueError(f"cannot read model state {state_path}: {exc}") from None
        state = (
            {k: v.detach().cpu().numpy().astype(np.float64) for k, v in raw.items()} if meta["has_network"] else None
        )
        rom = cls(
            meta["config"],
            PhysicsBaseline.from_dict(meta["physics"]),
            meta["envelope"],
            scalers=meta.get("scalers"),
            state=state,
            metrics=meta.get("metrics"),
        )
        warm_up(rom, rom.forward is not None)
        return rom


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def warm_up(model: EnvelopePolicy, network: bool) -> None:
    """Run the prediction paths of a just-loaded model (a PIROM or an ensemble) on its envelope's centre, so the
    caller's first query is as fast as the rest. The first calls otherwise pay one-off costs: NumPy/BLAS dispatch
    set-up, the thread pool and the BLAS controller of the batch path (``network``), the single-query path's
    per-thread buffers, and Python's own warm-up (3.11 specialises a function's bytecode only after it has run a
    few times, so a handful of scalar calls is not enough). The queries lie inside the envelope: ``outside_count``
    and every other attribute a user sees stay as they were."""
    (a0, a1), (c0, c1), (r0, r1) = model._valid_bounds  # the float fast path's box
    if not (a0 <= a1 and c0 <= c1 and r0 <= r1):  # an envelope beyond the plausible range: no fast path to warm
        return
    alpha, camber, re = 0.5 * (a0 + a1), 0.5 * (c0 + c1), math.sqrt(r0 * r1)
    if network:
        warm_up_batch()
    n = 4 * SCALAR_LOOP_MAX  # a batch pass, then the small-array path
    model.predict(np.full(n, alpha), np.full(n, camber), np.full(n, re))
    model.predict(np.array(alpha), np.array(camber), np.array(re))
    for _ in range(WARM_UP_QUERIES):  # the scalar path last: the control loop's next call finds it hot
        model.predict(alpha, camber, re)
