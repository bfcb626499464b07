"""Golden values: the committed fixture (tests/fixtures/make_rom_golden.py) must predict exactly what it recorded,
and retraining with the same seed must reproduce it: bit for bit in one process, within a stated tolerance on
another CPU."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import torch

from aerorom.rom import PIROM

torch.set_num_threads(1)
ROOT = Path(__file__).resolve().parents[2]
GOLDEN = ROOT / "tests" / "fixtures" / "rom_golden"


def _script():
    spec = importlib.util.spec_from_file_location("rom_make_golden", ROOT / "tests" / "fixtures" / "make_rom_golden.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _queries(golden):
    return (np.array(col, dtype=float) for col in zip(*golden["queries"]))


def _predict(rom, golden):
    # the fixture's queries reach beyond its training box on purpose (extrapolation is reproduced too)
    return rom.predict(*_queries(golden), outside="extrapolate")


def test_saved_model_reproduces_golden_values():
    golden = json.loads((GOLDEN / "golden.json").read_text())
    rom = PIROM.load(GOLDEN)
    cl, cd = _predict(rom, golden)
    np.testing.assert_allclose(cl, golden["cl"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(cd, golden["cd"], rtol=0, atol=1e-14)
    assert np.all(np.diff(np.array(golden["cl"])[:4]) > 0)  # the fixture itself is physical (CL rises with alpha)


# Retraining on another x86-64 CPU is not bit-exact: BLAS kernels sum in another order, and the last-bit differences
# compound over the training epochs (measured: 2.8e-9 in CL on a second machine of the same kind). The bounds are
# ~300x that and still ~1000x below the fixture's own error against its data, so a real change of the training
# (a new seed, schedule or loss) fails them while a different CPU does not.
CROSS_CPU_ATOL_CL = 1e-6
CROSS_CPU_ATOL_CD = 1e-7


def test_retraining_with_the_seed_reproduces_the_fixture_on_any_cpu():
    golden = json.loads((GOLDEN / "golden.json").read_text())
    rom = _script().train_golden()
    cl, cd = _predict(rom, golden)
    np.testing.assert_allclose(cl, golden["cl"], rtol=0, atol=CROSS_CPU_ATOL_CL)
    np.testing.assert_allclose(cd, golden["cd"], rtol=0, atol=CROSS_CPU_ATOL_CD)


def test_retraining_twice_in_one_process_is_bit_identical():
    script = _script()
    first, second = script.train_golden(), script.train_golden()
    golden = json.loads((GOLDEN / "golden.json").read_text())
    assert [a.tolist() for a in _predict(first, golden)] == [b.tolist() for b in _predict(second, golden)]
