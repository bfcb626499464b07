"""Seed ensemble of PI-ROMs: the mean of its members' CL and CD, with PIROM's API (pure NumPy inference).

One folder holds the members (``member_00/``, ``member_01/`` ..., each a normal PIROM folder) and a manifest
(``ensemble.json``: names, seeds, the members' weight digests, metrics). The single-query path evaluates all
members' networks at once: their layers are stacked into batched matrices (one ``matmul`` per layer for every
member and both branches), so the ensemble costs a few NumPy calls per query, not members x one PIROM query.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
from scipy.special import expit

from aerorom import io
from aerorom.rom.features import BASE_INPUTS, CD_FLOOR, LIFT_FEATURE, branch_columns, feature_names
from aerorom.rom.pirom import META_FILE, PIROM, _replace_folder
from aerorom.rom.query import INPUT_NAMES, VALID_RANGE, EnvelopePolicy, bad_input

MANIFEST_FILE = "ensemble.json"
ENSEMBLE_FORMAT_VERSION = 1
RAW = (*BASE_INPUTS, LIFT_FEATURE)  # raw feature order of the stacked network (alpha, camber, ln Re, CL_phys)
(_ALPHA_LO, _ALPHA_HI), (_CAMBER_LO, _CAMBER_HI), (_RE_LO, _RE_HI) = (VALID_RANGE[k] for k in INPUT_NAMES)
_ACTIVATIONS = {
    "tanh": np.tanh,
    "sigmoid": expit,
    "silu": lambda h: h * expit(h),
    "softplus": lambda h: np.logaddexp(0.0, h),
    "relu": lambda h: np.maximum(h, 0.0),
}


def _branch_maps(member: PIROM, prefix: str, columns: list[int], target: int, re_col: int | None):
    """One branch of one member as [(W, b)] on raw features (RAW order), de-standardised; an activation follows
    every map except the last, which yields (f,) or, with ``re_coupling: linear``, (f, g) with residual f + ln Re g."""
    state, s, cfg = member.state or {}, member.scalers or {}, member.config
    idx = sorted({int(k.split(".")[1]) for k in state if k.startswith(prefix + ".") and k.endswith(".weight")})
    layers = [
        (np.asarray(state[f"{prefix}.{i}.weight"], float), np.asarray(state[f"{prefix}.{i}.bias"], float)) for i in idx
    ]
    mean, std = np.asarray(s["feature_mean"], float), np.asarray(s["feature_std"], float)
    t_mean, t_std = float(s["target_mean"][target]), float(s["target_std"][target])
    positions = np.array([RAW.index(n) for n in s["feature_names"]])
    w0, b0 = layers[0]
    scaled = w0 / std[columns]
    wide = np.zeros((w0.shape[0], len(RAW)))
    wide[:, positions[columns]] = scaled
    maps = [(wide, b0 - scaled @ mean[columns])] + layers[1:]
    depth = int(cfg["depth"])
    hidden, chain = maps[:depth], maps[depth:]
    w_out, b_out = chain[0]
    for w, b in chain[1:]:  # identity layers and the output layer multiply out
        w_out, b_out = w @ w_out, w @ b_out + b
    if re_col is None:
        return hidden + [(w_out * t_std, b_out * t_std + t_mean)]
    shift, scale = mean[re_col] / std[re_col], t_std / std[re_col]
    w_f = (w_out[0] - shift * w_out[1]) * t_std
    b_f = (b_out[0] - shift * b_out[1]) * t_std + t_mean
    return hidden + [(np.vstack([w_f, w_out[1] * scale]), np.array([b_f, b_out[1] * scale]))]


# Pre-activation of the "bias neuron" carried through each hidden layer (as in forward.py): every layer is then one
# (batched) product with no separate bias add; NumPy call overhead dominates at this size.
_BIAS_INPUT = 40.0


class _StackedNetworks:
    """All members' lift and drag branches as one batch B = 2 * members (lift rows first, then drag)."""

    def __init__(self, members: list[PIROM]):
        cfg = members[0].config
        self.activation = _ACTIVATIONS[str(cfg["activation"])]
        self.depth = int(cfg["depth"])
        self.re_linear = cfg.get("re_coupling", "input") == "linear"
        branches = []
        for prefix, target in (("lift", 0), ("drag", 1)):
            for m in members:
                lift_cl_phys, lift_input = bool(m.config.get("lift_cl_phys")), bool(m.config["lift_input"])
                names = feature_names(m.config["inputs"], lift_input, lift_cl_phys)
                lift_cols, drag_cols, re_col = branch_columns(
                    names, m.config.get("re_coupling", "input"), lift_cl_phys, lift_input
                )
                branches.append(_branch_maps(m, prefix, lift_cols if target == 0 else drag_cols, target, re_col))
        self.n_branch = len(branches)
        carried = float(self.activation(np.array([_BIAS_INPUT]))[0])
        augmented = []  # per layer: (B, out (+1 bias neuron), in + 1)
        for i in range(len(branches[0])):
            v = 1.0 if i == 0 else carried
            hidden = i < len(branches[0]) - 1
            mats = []
            for b in branches:
                w, bias = b[i]
                aug = np.column_stack([w, bias / v])
                if hidden:
                    row = np.zeros(aug.shape[1])
                    row[-1] = _BIAS_INPUT / v
                    aug = np.vstack([aug, row])
                mats.append(aug)
            augmented.append(np.stack(mats))
        if self.depth == 0:
            self.first = None
            self.last = np.ascontiguousarray(augmented[0])
            self.hidden = []
        else:
            first = augmented[0]
            self.first = np.ascontiguousarray(first.reshape(-1, first.shape[2]))  # all branches: one mat-vec
            self.shape = (self.n_branch, first.shape[1], 1)
            self.hidden = [np.ascontiguousarray(w) for w in augmented[1:-1]]
            self.last = np.ascontiguousarray(augmented[-1])

    def residuals(self, x: np.ndarray) -> np.ndarray:
        """(F + 1,) raw features with a trailing 1 -> (B, n_out) raw residual outputs (before the ln Re coupling)."""
        if self.first is None:
            return np.matmul(self.last, x)
        act = self.activation
        h = act(self.first.dot(x)).reshape(self.shape)
        for w in self.hidden:
            h = act(np.matmul(w, h))
        return np.matmul(self.last, h)[:, :, 0]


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
        self._stack = _StackedNetworks(members) if all(has_net) and self.physics is not None else None
        self._n = len(members)

    @property
    def name(self) -> str:
        return str(self.config.get("name", "ensemble"))

    # ---------------------------------------------------------------------------------------------- prediction
    def _predict_checked(self, a: np.ndarray, c: np.ndarray, r: np.ndarray):
        if self._stack is not None and a.size == 1:
            cl, cd = self._predict_scalar(float(a.flat[0]), float(c.flat[0]), float(r.flat[0]))
            return np.full(a.shape, cl), np.full(a.shape, cd)
        outs = [m._predict_checked(a, c, r) for m in self.members]  # the members share the checked queries
        return np.mean([o[0] for o in outs], axis=0), np.mean([o[1] for o in outs], axis=0)

    def _predict_scalar(self, alpha_deg: float, camber: float, re: float) -> tuple[float, float]:
        if not _ALPHA_LO <= alpha_deg <= _ALPHA_HI:  # False for NaN: rejects NaN and inf too
            raise bad_input("alpha_deg", alpha_deg)
        if not _CAMBER_LO <= camber <= _CAMBER_HI:
            raise bad_input("camber", camber)
        if not _RE_LO <= re <= _RE_HI:
            raise bad_input("re", re)
        if self._stack is None:  # members with their own physics: one scalar query each
            pairs = [m._predict_scalar(alpha_deg, camber, re) for m in self.members]
            return math.fsum(p[0] for p in pairs) / self._n, math.fsum(p[1] for p in pairs) / self._n
        assert self.physics is not None
        cl, cd = self.physics.predict_scalar(alpha_deg, camber, re)
        log_re = math.log(re)
        out = self._stack.residuals(np.array((alpha_deg, camber, log_re, cl, 1.0)))
        res = out[:, 0] + log_re * out[:, 1] if self._stack.re_linear else out[:, 0]
        n = self._n
        lift, drag = res[:n].tolist(), res[n:]
        r_cl = math.fsum(lift) / n
        if self.positive_drag:
            return cl + r_cl, (cd if cd > CD_FLOOR else CD_FLOOR) * math.fsum(np.exp(drag).tolist()) / n
        return cl + r_cl, cd + math.fsum(drag.tolist()) / n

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
        directory.parent.mkdir(parents=True, exist_ok=True)
        work = Path(tempfile.mkdtemp(prefix=f".{directory.name}.", suffix=".tmp", dir=directory.parent))
        try:
            os.chmod(work, 0o777 & ~io.umask())
            manifest = self.manifest()
            digests = []
            for folder, member in zip(manifest["members"], self.members):
                member.save(work / folder)
                digests.append(json.loads((work / folder / META_FILE).read_text()).get("state_sha256"))
            manifest["state_sha256"] = digests
            io.write_json(work / MANIFEST_FILE, manifest)
            _replace_folder(work, directory)
        finally:
            if work.exists():
                shutil.rmtree(work)
        return directory

    @classmethod
    def load(cls, directory: str | os.PathLike) -> PIROMEnsemble:
        directory = Path(directory)
        path = directory / MANIFEST_FILE
        if not path.is_file():
            raise FileNotFoundError(f"ensemble manifest missing: {path}")
        manifest = json.loads(path.read_text())
        if manifest.get("format_version") != ENSEMBLE_FORMAT_VERSION:
            raise ValueError(f"{path}: format_version {manifest.get('format_version')} unsupported")
        members = [PIROM.load(directory / folder) for folder in manifest["members"]]
        for folder, digest in zip(manifest["members"], manifest.get("state_sha256") or []):
            got = json.loads((directory / folder / META_FILE).read_text()).get("state_sha256")
            if digest is not None and got != digest:
                raise ValueError(f"ensemble {directory}: {folder} does not match the manifest's digest")
        return cls(members, manifest.get("seeds"), manifest.get("metrics"))


def is_ensemble(directory: str | os.PathLike) -> bool:
    return (Path(directory) / MANIFEST_FILE).is_file()


def load_model(directory: str | os.PathLike) -> PIROM | PIROMEnsemble:
    """A model folder: an ensemble if it holds a manifest, otherwise one PIROM."""
    return PIROMEnsemble.load(directory) if is_ensemble(directory) else PIROM.load(directory)
