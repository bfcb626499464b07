"""XFOIL cost per point on this machine, for a few cases: a cold one-point process, one angle inside a running
sweep, and a whole sweep process divided by its angles.

    python benchmarks/xfoil_speed.py [--repeats 5]

The sweep is the paper's grid (-5..15 deg, 0.5 deg steps, 41 angles). "in-sweep" is the time from sending
``ALFA`` to XFOIL's next prompt (warm start from the neighbouring angle); "amortised" adds process start-up and
paneling spread over the sweep, which is what dataset generation pays per point.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import pandas as pd

from aerorom.data import xfoil
from aerorom.rom import speed

CASES = [("NACA2412", 1e6, 5.0), ("NACA0012", 3e5, 5.0), ("NACA4412", 5e5, 10.0)]
SWEEP = [-5.0 + 0.5 * i for i in range(41)]


def amortised_seconds_per_point(airfoil: str, re: float, repeats: int) -> float:
    times = []
    with tempfile.TemporaryDirectory() as work:
        for i in range(repeats):
            start = time.perf_counter()
            xfoil.run_polar(airfoil, re, SWEEP, out_path=Path(work) / f"{i}.pol")
            times.append((time.perf_counter() - start) / len(SWEEP))
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    rows = []
    for airfoil, re, alpha in CASES:
        rows.append(
            {
                "airfoil": airfoil,
                "re": f"{re:.0e}",
                "alpha_deg": alpha,
                "cold_single_point_ms": 1e3 * speed.time_single_point(airfoil, re, alpha, repeats=args.repeats),
                "in_sweep_ms_per_point": 1e3 * speed.time_sweep_per_point(airfoil, re, SWEEP, repeats=args.repeats),
                "amortised_sweep_ms_per_point": 1e3 * amortised_seconds_per_point(airfoil, re, args.repeats),
            }
        )
    print(f"XFOIL timing, median of {args.repeats} (sweep: {len(SWEEP)} angles -5..15 deg):")
    print(pd.DataFrame(rows).round(1).to_string(index=False))


if __name__ == "__main__":
    main()
