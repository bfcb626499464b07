"""How accurate must the ROM be for a given lap-time loss? QSS laps of the F1 car on two circuits with the
objective, predictive (and curvature) controllers deciding with a degraded copy of the plant (CL (1 + b) + smooth noise,
CD (1 + b) + smooth noise, seeded: aerorom.simulation.sensitivity), against the perfect decider (the plant).
With --envelope it also drives every circuit in tracks/racelines with both vehicles and reports the share of the
controller's queries outside the wing dataset's envelope (the wing ROM's). Prints tables; writes JSON + a plot.

    python benchmarks/lap_sensitivity.py [--circuits Spielberg Montreal] [--out reports/lap_sensitivity]
        [--controllers objective predictive curvature] [--envelope] [--table data/processed/wing/all.csv]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from threadpoolctl import threadpool_limits

from aerorom.apps import compose, vehicle_from_conf
from aerorom.config import to_schema
from aerorom.io import write_json
from aerorom.simulation.aero import XfoilTableAero
from aerorom.simulation.control import ControllerConfig
from aerorom.simulation.lap import SimConfig
from aerorom.simulation.sensitivity import (
    DEFAULT_CASES,
    envelope_survey,
    format_table,
    plot_sensitivity,
    run_sensitivity,
)
from aerorom.simulation.track import TrackConfig, build_track

REPO = Path(__file__).resolve().parents[1]


def controller_cfg(name: str) -> ControllerConfig:
    return to_schema(compose(f"controller={name}").controller, ControllerConfig, "controller")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", default=str(REPO / "data" / "processed" / "wing" / "all.csv"))
    ap.add_argument("--tracks-dir", default=str((REPO / ".." / "shared" / "tracks").resolve()))
    ap.add_argument("--circuits", nargs="+", default=["Spielberg", "Montreal"])
    ap.add_argument("--controllers", nargs="+", default=["objective", "predictive", "curvature"])
    ap.add_argument("--vehicle", default="f1")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--envelope", action="store_true", help="also survey every circuit's out-of-envelope share")
    ap.add_argument("--no-study", action="store_true", help="skip the sensitivity laps")
    ap.add_argument("--out", default=str(REPO / "reports" / "lap_sensitivity"))
    args = ap.parse_args()
    out = Path(args.out)
    start = time.perf_counter()
    plant = XfoilTableAero.from_csv(args.table)
    sim = SimConfig(method="qss", compare_fixed=False)
    result: dict = {"table": args.table, "vehicle": args.vehicle, "seed": args.seed}
    with threadpool_limits(limits=1, user_api="blas"):
        if not args.no_study:
            car = vehicle_from_conf(args.vehicle, plant)
            tracks = [build_track(TrackConfig(kind="circuit", name=c), args.tracks_dir) for c in args.circuits]
            rows = run_sensitivity(
                plant, car, tracks, [controller_cfg(c) for c in args.controllers], DEFAULT_CASES, sim, args.seed
            )
            print(format_table(rows))
            result["sensitivity"] = rows
            plot = plot_sensitivity(rows, out / "lap_sensitivity.png")
            print(f"plot: {plot}")
        if args.envelope:
            vehicles = {name: vehicle_from_conf(name, plant) for name in ("default", "f1")}
            names = sorted(p.stem for p in (Path(args.tracks_dir) / "racelines").glob("*.csv"))
            tracks = [build_track(TrackConfig(kind="circuit", name=n), args.tracks_dir) for n in names]
            survey = envelope_survey(plant, plant, vehicles, tracks, controller_cfg("predictive"), sim)
            print(f"\n{'vehicle':<8} {'track':<14} {'out of env':>10} {'Re min':>9} {'Re max':>9} {'lap [s]':>8}")
            for r in survey:
                print(
                    f"{r['vehicle']:<8} {r['track']:<14} {100 * r['rom_out_of_envelope_frac']:>9.2f}% "
                    f"{r['re_min']:>9.3g} {r['re_max']:>9.3g} {r['lap_time_s']:>8.2f}"
                )
            worst = max(r["rom_out_of_envelope_frac"] for r in survey)
            print(f"worst out-of-envelope share: {100 * worst:.2f} % (envelope Re {plant.envelope['re']})")
            result["envelope_survey"] = survey
            result["envelope"] = plant.envelope
    result["wall_s"] = time.perf_counter() - start
    path = write_json(out / "lap_sensitivity.json", result)
    print(f"json: {path}  ({result['wall_s']:.1f} s)")


if __name__ == "__main__":
    main()
