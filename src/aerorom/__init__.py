"""aerorom: an XFOIL-trained physics-informed reduced-order model (PI-ROM) driving an active rear wing.

One package per layer; imports point one way (see docs/ARCHITECTURE.md)::

    io, config  ->  data  ->  rom  ->  simulation  ->  workflow  ->  apps

The names below are what a user imports; each layer's package documents the rest.
"""

from __future__ import annotations

import importlib
from importlib.metadata import PackageNotFoundError, version
from typing import Any

try:
    __version__ = version("aerorom")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0+unknown"

# name -> module; loaded on first use so `import aerorom` stays cheap (torch, SciPy, MLflow load only when needed)
_EXPORTS = {
    "DatasetConfig": "aerorom.data.spec",
    "generate": "aerorom.data.generate",
    "prepare": "aerorom.data.prepare",
    "read_table": "aerorom.data.tables",
    "PIROM": "aerorom.rom.pirom",
    "load_model": "aerorom.rom.ensemble",
    "ModelConfig": "aerorom.rom.config",
    "fit_pirom": "aerorom.rom.train",
    "SectionModel": "aerorom.rom.query",
    "simulate_lap": "aerorom.simulation.lap",
    "SimConfig": "aerorom.simulation.lap",
    "LapResult": "aerorom.simulation.lap",
    "build_track": "aerorom.simulation.track",
    "build_vehicle": "aerorom.simulation.vehicle",
    "build_aero": "aerorom.simulation.aero",
    "build_plant_aero": "aerorom.simulation.aero",
    "build_controller": "aerorom.simulation.control",
}
__all__ = ["__version__", *sorted(_EXPORTS)]


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'aerorom' has no attribute {name!r}")
    return getattr(importlib.import_module(_EXPORTS[name]), name)
