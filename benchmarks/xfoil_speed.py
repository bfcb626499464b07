"""XFOIL cost per point on this machine: a cold one-point process vs a point inside a sweep, for a few cases.

    python benchmarks/xfoil_speed.py [--repeats 5]

The sweep uses the paper's grid (-5..15 deg, 0.5 deg steps, 41 angles); its figure amortises process start-up
over the sweep and is what dataset generation pays per point (``aerorom.xfoil.TYPICAL_SECONDS_PER_POINT``).
"""

from __future__ import annotations

import argparse

import pandas as pd

from aerorom import xfoil

CASES = [("NACA2412", 1e6, 5.0), ("NACA0012", 3e5, 5.0), ("NACA4412", 5e5, 10.0)]
SWEEP = [-5.0 + 0.5 * i for i in range(41)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    rows = []
    for airfoil, re, alpha in CASES:
        rows.append({
            "airfoil": airfoil, "re": f"{re:.0e}", "alpha_deg": alpha,
            "cold_single_point_ms": round(1e3 * xfoil.time_single_point(airfoil, re, alpha, repeats=args.repeats), 1),
            "sweep_ms_per_point": round(1e3 * xfoil.time_sweep_per_point(airfoil, re, SWEEP, repeats=args.repeats), 1),
        })
    print(f"XFOIL timing, median of {args.repeats} (sweep: {len(SWEEP)} angles -5..15 deg):")
    print(pd.DataFrame(rows).to_string(index=False))


if __name__ == "__main__":
    main()
