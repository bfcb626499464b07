"""Every controller vs fixed and drs on the sprint (default car) and real circuits (F1 car), deciding with the
PI-ROM and with the XFOIL table; prints the table and writes it (CSV + Markdown) and the bar plots.

    python benchmarks/lap_compare.py [--method qss|ode] [--model models/iteration2] [--circuits Spielberg,...]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd
from omegaconf import OmegaConf

from aerorom import track as T
from aerorom.aero import RomAero, XfoilTableAero
from aerorom.config import to_schema
from aerorom.io import write_csv, write_json, write_text
from aerorom.simulation.compare import compare_controllers, summary
from aerorom.simulation.plots import plot_comparison
from aerorom.vehicle import VehicleConfig, build_vehicle

REPO = Path(__file__).resolve().parents[1]
CIRCUITS = ("Spielberg", "Catalunya", "Hockenheim", "Budapest", "Montreal", "Sakhir")


def vehicle(name, plant):
    return build_vehicle(to_schema(OmegaConf.load(REPO / "conf" / "vehicle" / f"{name}.yaml"), VehicleConfig, "vehicle"), plant)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--method", default="qss", choices=["qss", "ode"])
    ap.add_argument("--model", default=str(REPO / "models" / "iteration2"))
    ap.add_argument("--table", default=str(REPO / "data" / "processed" / "paper" / "all.csv"))
    ap.add_argument("--tracks-dir", default=str((REPO / ".." / "shared" / "tracks").resolve()))
    ap.add_argument("--circuits", default=",".join(CIRCUITS))
    ap.add_argument("--out", default=str(REPO / "reports" / "lap_compare"))
    ap.add_argument("--metrics", default=None, help="also write the headline figures to this JSON file (DVC metrics)")
    args = ap.parse_args()

    plant = XfoilTableAero.from_csv(args.table)
    deciders = {"rom": RomAero.load(args.model), "xfoil_table": plant}
    cases = [(T.sprint(), vehicle("default", plant))]
    f1 = vehicle("f1", plant)
    for name in args.circuits.split(","):
        cases.append((T.from_csv(Path(args.tracks_dir) / "racelines" / f"{name}.csv", name=name), f1))
    table = compare_controllers(cases, plant, deciders, method=args.method)
    out = Path(args.out)
    write_csv(out / f"compare_{args.method}.csv", table)
    cols = ["track", "controller", "aero", "lap_time_s", "delta_vs_fixed_s", "delta_vs_drs_s", "energy_drag_kj",
            "drag_energy_vs_fixed_kj", "energy_wing_drag_kj", "rom_minus_table_s", "controller_step_p99_ms", "rom_out_of_envelope_frac"]
    with pd.option_context("display.width", 250, "display.max_columns", 20, "display.max_rows", 200):
        print(table[cols].round(3).to_string(index=False))
    try:
        text = table[cols].round(3).to_markdown(index=False)  # needs the optional `tabulate` package
    except ImportError:
        text = table[cols].round(3).to_string(index=False)
    write_text(out / f"compare_{args.method}.md", text + "\n")
    plot_comparison(table, out, suffix=f"_{args.method}")
    headline = summary(table)
    if args.metrics:
        write_json(args.metrics, headline)
    for k, v in headline.items():
        print(f"{k}: {v:.4f}")


if __name__ == "__main__":
    main()
