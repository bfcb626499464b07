"""The flapped section's PI-ROM on XFOIL polars off every grid it was made on (issue 26's own check).

    python benchmarks/section_offgrid.py [--model models/s1223] [--out reports/section_offgrid.csv]

Runs XFOIL on the S1223 at flap angles and Reynolds numbers that are neither training, validation nor test values
(flap -4.2, 6.3, 13.7 deg x Re 4.3e5, 1.15e6: the issue's measurement points), alpha -8..20 deg, and scores the
PI-ROM, its physics baseline and NeuralFoil (xxxlarge, xlarge; the same flapped geometry) there, above the separated
band (alpha >= -2 deg), in the attached range (-5..10) and in the band. Prints the table and writes it as CSV.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from aerorom.data import xfoil
from aerorom.data.polars import POLAR_COLUMNS, parse_polar
from aerorom.data.tables import POLAR_VALUES
from aerorom.rom import evaluation as ev
from aerorom.rom.ensemble import load_model
from aerorom.rom.neuralfoil import COMPARED_SIZES, neuralfoil_predictions

ROOT = Path(__file__).resolve().parents[1]
FLAPS = (-4.2, 6.3, 13.7)
RES = (4.3e5, 1.15e6)
ALPHAS = np.arange(-8.0, 20.5, 0.5)
SEPARATED_BELOW_DEG = -2.0  # conf/dataset/section.yaml


def polars(work: Path) -> pd.DataFrame:
    """XFOIL's polars of the S1223 at :data:`FLAPS` x :data:`RES` (a polar XFOIL cannot finish is left out)."""
    frames = []
    for flap in FLAPS:
        for re in RES:
            start = time.perf_counter()
            try:
                path = xfoil.run_polar("s1223", re, list(ALPHAS), 9.0, work / f"f{flap}_re{re:.0f}.pol", flap_deg=flap)
            except xfoil.XfoilError as exc:
                print(f"flap {flap:g}, Re {re:.3g}: XFOIL failed ({exc}); left out")
                continue
            polar = parse_polar(path).rename(columns=dict(zip(POLAR_COLUMNS, POLAR_VALUES)))
            print(f"flap {flap:g}, Re {re:.3g}: {len(polar)} points in {time.perf_counter() - start:.1f} s")
            frames.append(polar.assign(airfoil="s1223", flap_deg=flap, re=re))
    return pd.concat(frames, ignore_index=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default=str(ROOT / "models" / "s1223"))
    parser.add_argument("--out", default=str(ROOT / "reports" / "section_offgrid.csv"))
    args = parser.parse_args()
    rom = load_model(args.model)
    with tempfile.TemporaryDirectory(prefix="aerorom-offgrid-") as work:
        df = polars(Path(work))
    tables = {"rom": ev.predictions(rom, df), "physics": ev.physics_predictions(rom, df)}
    tables.update({f"neuralfoil_{size}": neuralfoil_predictions(df, size) for size in COMPARED_SIZES})
    table = ev.band_table(tables, SEPARATED_BELOW_DEG)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out, index=False)
    with pd.option_context("display.width", 160, "display.float_format", "{:.5g}".format):
        print(table.to_string(index=False))
    above = table[table["band"] == "above_band"].set_index("model")
    for coef in ("cl", "cd"):
        share = above.loc["rom", f"{coef}_mae"] / above.loc["neuralfoil_xxxlarge", f"{coef}_mae"]
        print(f"{coef.upper()} MAE above the band: PI-ROM / NeuralFoil xxxlarge = 1/{1 / share:.1f}")


if __name__ == "__main__":
    main()
