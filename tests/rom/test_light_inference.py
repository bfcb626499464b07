"""ROM inference stays light: its modules import with only the base install (pyproject's ``dependencies`` and what
they require), so a user who wants only the ROM gets no torch, MLflow, DVC or Hydra.

The probe runs in a fresh interpreter whose imports of anything outside the base install fail as they would on a
machine without it (optional imports a library tries and does without, such as pandas' pyarrow, then fall back)."""

from __future__ import annotations

import importlib.metadata
import json
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

REPO = Path(__file__).resolve().parents[2]
INFERENCE_MODULES = ("aerorom.rom.pirom", "aerorom.rom.ensemble", "aerorom.rom.query", "aerorom.rom.forward")
NEVER = ("torch", "mlflow", "dvc", "hydra", "optuna", "sklearn", "matplotlib", "numba")
GOLDEN = REPO / "tests" / "fixtures" / "rom_golden"
PROBE = """
import importlib, importlib.abc, json, sys
absent = set(json.loads(sys.argv[1]))

class BaseInstallOnly(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in absent:
            raise ModuleNotFoundError(f"No module named {name!r} (not in the base install)", name=name)
        return None

sys.meta_path.insert(0, BaseInstallOnly())
for module in sys.argv[3:]:
    importlib.import_module(module)
from aerorom.rom.pirom import PIROM
cl, cd = PIROM.load(sys.argv[2]).predict(2.0, 0.02, 5e5, outside="clip")  # a saved model answers, too
assert cd > 0, (cl, cd)
print(json.dumps(sorted({m.split(".")[0] for m in sys.modules})))
"""


def _base_distributions() -> set[str]:
    """The base dependencies and, transitively, what they require without extras (canonical names)."""
    todo = [Requirement(r) for r in tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["dependencies"]]
    seen: set[str] = set()
    while todo:
        req = todo.pop()
        name = canonicalize_name(req.name)
        if name in seen or (req.marker is not None and not req.marker.evaluate({"extra": ""})):
            continue
        seen.add(name)
        todo += [Requirement(r) for r in importlib.metadata.requires(req.name) or []]
    return seen


@pytest.mark.slow
def test_rom_inference_loads_and_predicts_with_the_base_install_only():
    base = _base_distributions()
    assert not base & {canonicalize_name(n) for n in ("torch", "mlflow", "dvc", "hydra-core", "optuna")}
    # modules of installed distributions outside the base install (aerorom itself and the stdlib are not among them)
    absent = [
        module
        for module, dists in importlib.metadata.packages_distributions().items()
        if not any(canonicalize_name(d) in base | {"aerorom"} for d in dists)
    ]
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    done = subprocess.run(
        [sys.executable, "-c", PROBE, json.dumps(absent), str(GOLDEN), *INFERENCE_MODULES],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
        cwd=REPO,
    )
    assert done.returncode == 0, done.stderr.strip().splitlines()[-1]
    loaded = set(json.loads(done.stdout))
    assert not loaded & set(NEVER)
