"""Sanity figures of the committed `paper` data: zero-lift angle and lift slope per airfoil at Re 1e6, against
thin-airfoil theory, plus the XFOIL cost per point.

    python benchmarks/data_sanity.py [--processed data/processed/paper] [--re 1e6] [--fit-min -4] [--fit-max 6]

The lift line is a least-squares fit of cl(alpha) over the attached range [fit-min, fit-max] deg (outliers
excluded). Theory: slope 2*pi per rad; zero-lift angle from the thin-airfoil integral over the NACA 4-digit
camber line, alpha0 = -(1/pi) * int_0^pi dz/dx (cos(theta) - 1) dtheta.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.integrate import quad

from aerorom.data.naca import naca4_params
from aerorom.data.spec import DatasetConfig
from aerorom.data.spec import alphas as alpha_grid
from aerorom.rom import speed

REPO = Path(__file__).resolve().parents[1]


def thin_airfoil_alpha0_deg(camber: float, camber_pos: float) -> float:
    """Zero-lift angle of a NACA 4-digit mean line by thin-airfoil theory."""
    if camber == 0:
        return 0.0
    m, p = camber, camber_pos

    def slope(theta: float) -> float:
        x = 0.5 * (1 - math.cos(theta))
        return 2 * m / p**2 * (p - x) if x < p else 2 * m / (1 - p) ** 2 * (p - x)

    split = math.acos(1 - 2 * p)
    integrand = lambda t: slope(t) * (math.cos(t) - 1)
    total = quad(integrand, 0, split)[0] + quad(integrand, split, math.pi)[0]
    return math.degrees(-total / math.pi)


def lift_line(polar: pd.DataFrame, lo: float, hi: float) -> tuple[float, float, int]:
    """(slope per deg, zero-lift angle deg, points used) of cl over lo <= alpha <= hi."""
    use = polar[(polar["alpha_deg"] >= lo) & (polar["alpha_deg"] <= hi) & ~polar["outlier"]]
    slope, intercept = np.polyfit(use["alpha_deg"], use["cl"], 1)
    return slope, -intercept / slope, len(use)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--processed", type=Path, default=REPO / "data" / "processed" / "paper")
    parser.add_argument("--re", type=float, default=1e6)
    parser.add_argument("--fit-min", type=float, default=-4.0)
    parser.add_argument("--fit-max", type=float, default=6.0)
    parser.add_argument("--repeats", type=int, default=5, help="XFOIL timing repeats (median)")
    args = parser.parse_args()

    table = pd.read_csv(args.processed / "all.csv")
    at_re = table[np.isclose(table["re"], args.re)]
    if at_re.empty:
        raise SystemExit(f"no rows at Re={args.re:g} in {args.processed / 'all.csv'}")
    rows = []
    for airfoil, polar in at_re.groupby("airfoil"):
        camber, camber_pos, _ = naca4_params(airfoil)
        slope, alpha0, n = lift_line(polar, args.fit_min, args.fit_max)
        rows.append(
            {
                "airfoil": airfoil,
                "points": n,
                "alpha0_deg": round(alpha0, 2),
                "alpha0_theory_deg": round(thin_airfoil_alpha0_deg(camber, camber_pos), 2),
                "slope_per_deg": round(slope, 4),
                "slope_theory_per_deg": round(2 * math.pi * math.pi / 180, 4),
                "slope_ratio": round(slope / (2 * math.pi * math.pi / 180), 3),
                "cl_max": round(polar["cl"].max(), 3),
                "cd_min": round(polar["cd"].min(), 5),
            }
        )
    print(
        f"Lift line of {args.processed / 'all.csv'} at Re={args.re:g}, fit over alpha in "
        f"[{args.fit_min:g}, {args.fit_max:g}] deg:"
    )
    print(pd.DataFrame(rows).to_string(index=False))

    sweep = [float(a) for a in alpha_grid(DatasetConfig(name="paper", airfoils=["NACA2412"], re=[1e6]))]
    single = speed.time_single_point("NACA2412", 1e6, 5.0, repeats=args.repeats)
    per_point = speed.time_sweep_per_point("NACA2412", 1e6, sweep, repeats=max(1, args.repeats // 2))
    print(f"\nXFOIL cost (NACA 2412, Re 1e6, median of {args.repeats}):")
    print(f"  cold process, one point (alpha 5 deg): {single * 1e3:.1f} ms")
    print(f"  one angle inside the running paper sweep ({len(sweep)} angles): {per_point * 1e3:.1f} ms/point")
    recorded = REPO / "metrics" / "data" / "paper.json"
    if recorded.exists():
        metrics = json.loads(recorded.read_text())
        if "xfoil_seconds_per_point" in metrics:
            print(
                f"  generation of the committed data ({recorded.relative_to(REPO)}): "
                f"{1e3 * metrics['xfoil_seconds_per_point']:.1f} ms/point, whole processes, "
                f"{metrics['polars_run']} polars"
            )


if __name__ == "__main__":
    main()
