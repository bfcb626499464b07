"""Golden values: the committed fixture (benchmarks/rom_make_golden.py) must predict exactly what it recorded,
and retraining with the same seed must reproduce it."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import torch

from aerorom.rom import PIROM

torch.set_num_threads(1)
ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "data" / "rom_golden"


def _script():
    spec = importlib.util.spec_from_file_location("rom_make_golden", ROOT / "benchmarks" / "rom_make_golden.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _queries(golden):
    return (np.array(col, dtype=float) for col in zip(*golden["queries"]))


def test_saved_model_reproduces_golden_values():
    golden = json.loads((GOLDEN / "golden.json").read_text())
    rom = PIROM.load(GOLDEN)
    cl, cd = rom.predict(*_queries(golden))
    np.testing.assert_allclose(cl, golden["cl"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(cd, golden["cd"], rtol=0, atol=1e-14)
    assert np.all(np.diff(np.array(golden["cl"])[:4]) > 0)  # the fixture itself is physical (CL rises with alpha)


def test_retraining_with_the_seed_reproduces_the_fixture():
    golden = json.loads((GOLDEN / "golden.json").read_text())
    rom = _script().train_golden()
    cl, cd = rom.predict(*_queries(golden))
    np.testing.assert_allclose(cl, golden["cl"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(cd, golden["cd"], rtol=0, atol=1e-10)
