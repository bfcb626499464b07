"""Thin Hydra entry points, one per pipeline stage (console scripts ``aerorom-*``)."""

from __future__ import annotations

import os
from pathlib import Path


def conf_dir() -> str:
    """Absolute path of the Hydra config directory: env ``AEROROM_CONF`` or ``<repo>/conf`` beside ``src/``."""
    override = os.environ.get("AEROROM_CONF")
    return str(Path(override).resolve() if override else Path(__file__).resolve().parents[3] / "conf")
