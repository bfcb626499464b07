"""Regenerate the golden PI-ROM fixture in tests/data/rom_golden/ (run after an intended change of the model).

    python benchmarks/rom_make_golden.py

Trains a tiny model deterministically on the synthetic polars of tests/test_rom_support.py, saves it with
``PIROM.save`` and records its predictions at fixed query points in ``golden.json``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from test_rom_support import synthetic_polars  # noqa: E402

from aerorom.io import write_json  # noqa: E402
from aerorom.rom.train import fit_pirom  # noqa: E402

GOLDEN_DIR = ROOT / "tests" / "data" / "rom_golden"
GOLDEN_CONFIG = {"name": "golden", "width": 8, "depth": 2, "epochs": 120, "lr": 0.01, "eval_every": 5,
                 "weight_decay": 1e-4}
GOLDEN_SEED = 123
# (alpha_deg, camber, re): inside the envelope, at its edges and outside it
GOLDEN_QUERIES = [(-4.0, 0.0, 3e5), (0.0, 0.01, 5e5), (5.0, 0.02, 8e5), (10.0, 0.04, 6e5), (12.0, 0.03, 1e6),
                  (15.0, 0.0, 2e6), (-8.0, 0.05, 2e5)]


def golden_data():
    df = synthetic_polars()
    val = df[df["re"] == 5e5]
    return df.drop(val.index), val


def train_golden():
    torch.set_num_threads(1)
    return fit_pirom(*golden_data(), GOLDEN_CONFIG, seed=GOLDEN_SEED, progress=False)[0]


def main() -> None:
    rom = train_golden()
    rom.save(GOLDEN_DIR)
    a, c, r = (np.array(col, dtype=float) for col in zip(*GOLDEN_QUERIES))
    cl, cd = rom.predict(a, c, r)
    write_json(GOLDEN_DIR / "golden.json", {"queries": GOLDEN_QUERIES, "cl": cl.tolist(), "cd": cd.tolist(),
                                            "config": GOLDEN_CONFIG, "seed": GOLDEN_SEED})
    print(f"wrote {GOLDEN_DIR}: cl={np.round(cl, 6).tolist()} cd={np.round(cd, 7).tolist()}")


if __name__ == "__main__":
    main()
