"""ODE vs QSS cross-check for a fixed wing (target: lap times within 1 %) on the sprint and real circuits, plus
the ODE's energy balance and grip usage; prints a table. Circuits are loaded as the pipeline loads them
(conf/track/circuit.yaml: racing line, its smoothing).

    python benchmarks/lap_crosscheck.py [--circuits Spielberg,Sakhir,...]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from aerorom.apps import compose, vehicle_from_conf
from aerorom.simulation import simulate_lap
from aerorom.simulation import track as T
from aerorom.simulation.aero import XfoilTableAero
from aerorom.simulation.control import ControllerConfig, build_controller
from aerorom.simulation.lap import SimConfig

REPO = Path(__file__).resolve().parents[1]
CIRCUITS = ("Spielberg", "Catalunya", "Hockenheim", "Budapest", "Montreal", "Sakhir")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", default=str(compose().aero.table_csv))  # the plant the pipeline uses
    ap.add_argument("--tracks-dir", default=str((REPO / ".." / "shared" / "tracks").resolve()))
    ap.add_argument("--circuits", default=",".join(CIRCUITS))
    args = ap.parse_args()
    plant = XfoilTableAero.from_csv(args.table)

    def car(name):
        return vehicle_from_conf(name, plant)

    smoothing = float(compose("track=circuit").track.smoothing_m)
    cases = [(T.sprint(), car("default"))] + [
        (T.from_csv(Path(args.tracks_dir) / "racelines" / f"{n}.csv", smoothing_m=smoothing, name=n), car("f1"))
        for n in args.circuits.split(",")
    ]
    rows = []
    for track, vehicle in cases:
        ctl = build_controller(ControllerConfig(kind="fixed"), plant, vehicle, track)
        qss = simulate_lap(track, vehicle, ctl, plant, SimConfig(method="qss")).metrics
        ode = simulate_lap(track, vehicle, ctl, plant, SimConfig(method="ode")).metrics
        rows.append(
            {
                "track": track.name,
                "vehicle": vehicle.name,
                "qss_lap_s": qss["lap_time_s"],
                "ode_lap_s": ode["lap_time_s"],
                "diff_pct": 100 * (ode["lap_time_s"] / qss["lap_time_s"] - 1),
                "qss_drag_kj": qss["energy_drag_kj"],
                "ode_drag_kj": ode["energy_drag_kj"],
                "ode_energy_balance_err": ode["energy_balance_error_frac"],
                "ode_grip_usage_max": ode["grip_usage_max"],
                "ode_lateral_offset_max_m": ode["lateral_offset_max_m"],
            }
        )
    table = pd.DataFrame(rows)
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(table.round(4).to_string(index=False))
    print(f"max |ODE - QSS| lap time: {table['diff_pct'].abs().max():.3f} % (target <= 1 %)")


if __name__ == "__main__":
    main()
