"""Seed ensemble of PI-ROMs: the mean of its members' CL and CD, with PIROM's API (NumPy inference).

One folder holds the members (``member_00/``, ``member_01/`` ..., each a normal PIROM folder) and a manifest
(``ensemble.json``: names, seeds, the members' weight digests, metrics). All members' networks are evaluated
together (``forward.Network``: one stack of maps per layer for every member and both branches).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from aerorom import io
from aerorom.rom.forward import Network
from aerorom.rom.pirom import META_FILE, PIROM, STATE_FILE, ResidualModel, parse_json, read_folder
from aerorom.rom.query import Envelope, as_envelope

MANIFEST_FILE = "ensemble.json"
ENSEMBLE_FORMAT_VERSION = 2


class PIROMEnsemble(ResidualModel):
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
        if len({m.inputs for m in members}) != 1:
            raise ValueError(f"ensemble members must share their inputs, got {sorted({m.inputs for m in members})}")
        self._set_envelope({k: (max(e[k][0] for e in env), min(e[k][1] for e in env)) for k in members[0].inputs})
        physics = [json.dumps(m.physics.to_dict(), sort_keys=True) for m in members]
        self.physics = members[0].physics if len(set(physics)) == 1 else None  # None: each member has its own fit
        # members trained on the same rows share one baseline: it is evaluated once for all of them
        self.baselines = [self.physics] if self.physics is not None else [m.physics for m in members]
        has_net = [m.state is not None for m in members]
        if any(has_net) and not all(has_net):
            raise ValueError("ensemble members must all have a residual network, or none")
        self.network = Network([(m.config, m.scalers, m.state) for m in members]) if all(has_net) else None  # type: ignore[misc]

    @property
    def name(self) -> str:
        return str(self.config.get("name", "ensemble"))

    def save(self, directory: str | os.PathLike) -> Path:
        """Write the folder (members + manifest) as one unit: built beside ``directory``, then swapped in."""
        directory = Path(directory)
        folders = [f"member_{i:02d}" for i in range(len(self.members))]
        manifest: dict = {
            "format_version": ENSEMBLE_FORMAT_VERSION,
            "kind": "pirom_ensemble",
            "name": self.name,
            "members": folders,
            "seeds": self.seeds,
            "envelope": {k: list(v) for k, v in self.envelope.items()},
            "metrics": self.metrics,
        }
        with io.atomic_folder(directory) as work:
            digests = []
            for folder, member in zip(folders, self.members):
                member.save(work / folder)
                digests.append(json.loads((work / folder / META_FILE).read_text())["state_sha256"])
            manifest["state_sha256"] = digests
            io.write_json(work / MANIFEST_FILE, manifest)
        return directory

    @classmethod
    def load(cls, directory: str | os.PathLike) -> PIROMEnsemble:
        """The ensemble saved in ``directory``: the manifest and every member's files read from one version of
        the folder (see ``pirom.read_folder``); a FileNotFoundError or ValueError names the file at fault."""
        directory = Path(directory)
        path = directory / MANIFEST_FILE
        if not path.is_file():
            raise FileNotFoundError(f"ensemble manifest missing: {path}")
        folders = _members(path, read_folder(directory, {"": (MANIFEST_FILE,)})[MANIFEST_FILE])
        # the manifest again with every member's files, all from one version of the folder: the digests it records
        # then match its members, whatever a concurrent save did after the first read of the member names
        files = read_folder(directory, {"": (MANIFEST_FILE,), **{f: (META_FILE, STATE_FILE) for f in folders}})
        manifest = json.loads(files[MANIFEST_FILE])
        if _members(path, files[MANIFEST_FILE]) != folders:  # a save of another ensemble size came in between
            return cls.load(directory)
        members = []
        for folder, digest in zip(folders, manifest["state_sha256"]):
            meta, weights = files[os.path.join(folder, META_FILE)], files[os.path.join(folder, STATE_FILE)]
            member = PIROM.from_bytes(directory / folder, meta, weights)
            if json.loads(meta)["state_sha256"] != digest:
                raise ValueError(f"ensemble {directory}: {folder} does not match the manifest's digest")
            members.append(member)
        return cls(members, manifest.get("seeds"), manifest.get("metrics"))


def _members(path: Path, raw: bytes) -> list[str]:
    """The member folders a manifest names (a ValueError names the file if it is malformed)."""
    manifest = parse_json(path, raw, ("format_version", "members", "state_sha256"))
    if manifest["format_version"] != ENSEMBLE_FORMAT_VERSION:
        raise ValueError(f"{path}: format_version {manifest['format_version']} unsupported")
    folders, digests = manifest["members"], manifest["state_sha256"]
    if not (isinstance(folders, list) and folders and all(isinstance(f, str) and "/" not in f for f in folders)):
        raise ValueError(f"{path}: members must be a list of folder names, got {folders!r:.80}")
    if not (isinstance(digests, list) and len(digests) == len(folders)):
        raise ValueError(f"{path}: state_sha256 must give one digest per member")
    return folders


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
