"""Seed ensemble of PI-ROMs: the mean of its members' CL and CD, with PIROM's API (pure NumPy inference).

One folder holds the members (``member_00/``, ``member_01/`` ..., each a normal PIROM folder) and a manifest
(``ensemble.json``: names, seeds, the members' weight digests, metrics). The single-query path evaluates all
members' networks at once: their layers are stacked into batched matrices (one ``matmul`` per layer for every
member and both branches), so the ensemble costs a few NumPy calls per query, not members x one PIROM query.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from aerorom import io
from aerorom.rom.forward import StackedForward, check_batch_dtype
from aerorom.rom.pirom import META_FILE, PIROM, SCALAR_LOOP_MAX, warm_up
from aerorom.rom.query import INPUT_NAMES, Envelope, EnvelopePolicy, as_envelope

MANIFEST_FILE = "ensemble.json"
ENSEMBLE_FORMAT_VERSION = 1


class PIROMEnsemble(EnvelopePolicy):
    """Mean of several PI-ROMs (usually one configuration trained from different seeds); PIROM's prediction API
    (with the out-of-envelope policy of :class:`~aerorom.rom.query.EnvelopePolicy`)."""

    def __init__(self, members: list[PIROM], seeds: list[int] | None = None, metrics: dict | None = None):
        if not members:
            raise ValueError("an ensemble needs at least one member")
        keys = ("inputs", "lift_input", "lift_cl_phys", "positive_drag", "re_coupling", "width", "depth", "activation")
        first = {k: members[0].config.get(k) for k in keys}
        for m in members[1:]:
            if {k: m.config.get(k) for k in keys} != first:
                raise ValueError("ensemble members must share one architecture (inputs, width, depth, activation ...)")
        self.members = list(members)
        self.seeds = [int(s) for s in seeds] if seeds is not None else list(range(len(members)))
        if len(self.seeds) != len(self.members):
            raise ValueError("seeds must have one entry per member")
        self.metrics = dict(metrics or {})
        self.config = dict(members[0].config)
        self.config["ensemble_size"] = len(members)
        self.positive_drag = members[0].positive_drag
        env = [m.envelope for m in members]  # the box every member was trained in (normally identical)
        self._set_envelope({k: (max(e[k][0] for e in env), min(e[k][1] for e in env)) for k in INPUT_NAMES})
        physics = [json.dumps(m.physics.to_dict(), sort_keys=True) for m in members]
        self.physics = members[0].physics if len(set(physics)) == 1 else None  # shared physics: the fast path
        has_net = [m.state is not None for m in members]
        if any(has_net) and not all(has_net):
            raise ValueError("ensemble members must all have a residual network, or none")
        # all members' networks as one evaluator: the fused batch path, and single queries (one stacked call per
        # layer for every member and branch)
        self._stack = StackedForward([m.forward for m in members]) if all(has_net) else None  # type: ignore[misc]
        # with shared physics, a single query is one compiled call (physics, every member's network, the mean)
        self._point = (
            self._stack.single_query.with_model(self.physics, self.positive_drag)
            if self._stack is not None and self.physics is not None
            else None
        )
        if self._point is not None:  # the instance's _predict_valid is the call itself: no Python frame (~0.1 us)
            self._predict_valid = self._point  # type: ignore[method-assign]
        self._n = len(members)

    @property
    def name(self) -> str:
        return str(self.config.get("name", "ensemble"))

    @property
    def batch_dtype(self) -> str:
        """As ``PIROM.batch_dtype``, for the fused pass over all members."""
        return "float64" if self._stack is None else self._stack.dtype.name

    @batch_dtype.setter
    def batch_dtype(self, dtype: str) -> None:
        if self._stack is not None:
            self._stack = self._stack.astype(check_batch_dtype(dtype))

    # ---------------------------------------------------------------------------------------------- prediction
    def _predict_checked(self, a: np.ndarray, c: np.ndarray, r: np.ndarray):
        if self._stack is None:  # physics-only members: each answers the checked queries
            outs = [m._predict_checked(a, c, r) for m in self.members]
            return np.mean([o[0] for o in outs], axis=0), np.mean([o[1] for o in outs], axis=0)
        shape = a.shape
        a, c, r = a.ravel(), c.ravel(), r.ravel()
        if a.size <= SCALAR_LOOP_MAX:  # a batch pass has a fixed cost of tens of us
            pairs = [self._predict_valid(*q) for q in zip(a.tolist(), c.tolist(), r.tolist())]  # checked above
            return np.array([p[0] for p in pairs]).reshape(shape), np.array([p[1] for p in pairs]).reshape(shape)
        # every member's network in one fused, chunked pass (bounded memory), then the mean
        physics = self.physics if self.physics is not None else [m.physics for m in self.members]
        cl, cd = self._stack.predict(a, c, r, physics, self.positive_drag)
        return cl.reshape(shape), cd.reshape(shape)

    def _predict_valid(self, alpha_deg: float, camber: float, re: float) -> tuple[float, float]:
        """(CL, CD) of one plausible float query: the members' mean."""
        if self._point is not None:  # shared physics: one compiled call (kernels.coefficients)
            return self._point(alpha_deg, camber, re)
        if self.physics is None:  # members with their own physics fits: each member's network sees its own CL
            n = self._n
            pairs = [m._predict_valid(alpha_deg, camber, re) for m in self.members]
            return sum(p[0] for p in pairs) / n, sum(p[1] for p in pairs) / n
        return self.physics.predict_scalar(alpha_deg, camber, re)  # physics-only members: all equal to it

    # ---------------------------------------------------------------------------------------------- persistence
    def manifest(self) -> dict:
        return {
            "format_version": ENSEMBLE_FORMAT_VERSION,
            "kind": "pirom_ensemble",
            "name": self.name,
            "members": [f"member_{i:02d}" for i in range(self._n)],
            "seeds": self.seeds,
            "envelope": {k: list(v) for k, v in self.envelope.items()},
            "metrics": self.metrics,
        }

    def save(self, directory: str | os.PathLike) -> Path:
        """Write the folder (members + manifest) as one unit: built beside ``directory``, then swapped in."""
        directory = Path(directory)
        with io.atomic_folder(directory) as work:
            manifest = self.manifest()
            digests = []
            for folder, member in zip(manifest["members"], self.members):
                member.save(work / folder)
                digests.append(json.loads((work / folder / META_FILE).read_text()).get("state_sha256"))
            manifest["state_sha256"] = digests
            io.write_json(work / MANIFEST_FILE, manifest)
        return directory

    @classmethod
    def load(cls, directory: str | os.PathLike) -> PIROMEnsemble:
        directory = Path(directory)
        path = directory / MANIFEST_FILE
        if not path.is_file():
            raise FileNotFoundError(f"ensemble manifest missing: {path}")
        try:
            manifest = json.loads(path.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise ValueError(f"malformed ensemble manifest {path}: {exc}") from None
        if not isinstance(manifest, dict):
            raise ValueError(f"malformed ensemble manifest {path}: expected a JSON object")
        if manifest.get("format_version") != ENSEMBLE_FORMAT_VERSION:
            raise ValueError(f"{path}: format_version {manifest.get('format_version')} unsupported")
        members = [PIROM.load(directory / folder) for folder in manifest["members"]]
        for folder, digest in zip(manifest["members"], manifest.get("state_sha256") or []):
            got = json.loads((directory / folder / META_FILE).read_text()).get("state_sha256")
            if digest is not None and got != digest:
                raise ValueError(f"ensemble {directory}: {folder} does not match the manifest's digest")
        ensemble = cls(members, manifest.get("seeds"), manifest.get("metrics"))
        warm_up(ensemble, ensemble._stack is not None)  # each member's load warmed its own paths, not these
        return ensemble


def is_ensemble(directory: str | os.PathLike) -> bool:
    return (Path(directory) / MANIFEST_FILE).is_file()


def saved_envelope(directory: str | os.PathLike) -> Envelope:
    """The envelope a saved model folder declares (an ensemble's manifest, else a PIROM's ``meta.json``), read
    without loading the weights; a ValueError names the file if it declares none."""
    directory = Path(directory)
    path = directory / (MANIFEST_FILE if is_ensemble(directory) else META_FILE)
    try:
        raw = json.loads(path.read_text())["envelope"]
    except (OSError, KeyError, TypeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path} does not declare a model envelope ({type(exc).__name__}: {exc})") from None
    return as_envelope(raw)


def load_model(directory: str | os.PathLike) -> PIROM | PIROMEnsemble:
    """A model folder: an ensemble if it holds a manifest, otherwise one PIROM."""
    return PIROMEnsemble.load(directory) if is_ensemble(directory) else PIROM.load(directory)
