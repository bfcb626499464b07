"""The data tests' shared real XFOIL output, computed once per session."""

from __future__ import annotations

from pathlib import Path

import pytest

from aerorom.data import xfoil


@pytest.fixture(scope="session")
def real_polar(tmp_path_factory) -> Path:
    """A real XFOIL polar (NACA 4412, Re 3e5, alpha -2..3); tests copy it before editing."""
    out = tmp_path_factory.mktemp("polar") / "NACA4412_Re300000_N9.pol"
    return xfoil.run_polar("NACA4412", 3e5, [-2, -1, 0, 1, 2, 3], out_path=out)
