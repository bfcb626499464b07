"""The ROM tests' shared inputs, trained once per session: synthetic polars split by Re, and a small PI-ROM."""

from __future__ import annotations

import pytest
import torch

from aerorom.rom.train import fit_pirom
from tests.helpers.synthetic import TINY, split_at_re, synthetic_polars

torch.set_num_threads(1)


@pytest.fixture(scope="session")
def data():
    """(train, val) synthetic polars; val is the Re = 5e5 polars."""
    return split_at_re(synthetic_polars())


@pytest.fixture(scope="session")
def rom(data):
    """A TINY PI-ROM, seed 0 (not modified by any test)."""
    return fit_pirom(*data, TINY, seed=0, progress=False)[0]


@pytest.fixture(scope="session")
def other_rom(data):
    """The same TINY PI-ROM trained with seed 1: other weights for the same inputs."""
    return fit_pirom(*data, TINY, seed=1, progress=False)[0]
