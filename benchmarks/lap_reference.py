"""The F1 car against TUM's laptime-simulation: lap times, steady cornering speeds on circles and the DRS gain from
/work/shared/tracks/reference_laptimes.csv (targets: every lap within 2 %, their mean within 1.5 %, circles within
3 %, the DRS gain of the same order). One car (conf/vehicle/f1.yaml), no per-track tuning; circuits are loaded as
the pipeline loads them (conf/track/circuit.yaml). Prints a table, writes JSON and a bar chart into --out.

DRS: TUM lowers the car's drag area c_w_a by 17 % in its official zones, on the throttle only. Here the zones are
where the project's `drs` controller opens (no |kappa| above drs_kappa_open within drs_lookahead_m), so there are
more of them than the official ones: the gain is compared for its order of magnitude only.

    python benchmarks/lap_reference.py [--out reports/lap_reference] [--table data/processed/wing/all.csv]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from aerorom.apps import compose, vehicle_from_conf
from aerorom.io import save_figure, write_json
from aerorom.simulation import simulate_lap
from aerorom.simulation import track as T
from aerorom.simulation.aero import XfoilTableAero
from aerorom.simulation.control import ControllerConfig, build_controller
from aerorom.simulation.lap import SimConfig
from aerorom.simulation.qss import lap_times, speed_profile, wing_coefficients_at

REPO = Path(__file__).resolve().parents[1]
TRACKS = (REPO / ".." / "shared" / "tracks").resolve()
DRS_DRAG_FACTOR = 0.17  # TUM: c_w_a is 17 % lower with the DRS open
TARGET_LAP_PCT, TARGET_MEAN_PCT, TARGET_CIRCLE_PCT = 2.0, 1.5, 3.0


def read_reference(path: Path) -> pd.DataFrame:
    return pd.read_csv(path, comment="#")


def circle_speed(car, plant, radius: float, ctl: ControllerConfig) -> float:
    """Steady cornering speed (m/s) with the fixed wing, its CL at the Reynolds number of that speed."""
    v = 50.0
    for _ in range(20):
        cl, _ = wing_coefficients_at(car, plant, np.array([ctl.alpha_deg]), np.array([ctl.camber]), np.array([v]))
        v_new = float(car.cornering_speed_limit(1.0 / radius, car.wing_area * float(cl[0])))
        if abs(v_new - v) < 1e-6 * v:
            break
        v = v_new
    return v_new


def qss_lap(car, plant, track, ctl: ControllerConfig, drs_open=None, ds: float = 5.0, iterations: int = 5) -> float:
    """Fixed-wing QSS lap; with drs_open (bool per node) the car's drag area is 17 % lower there on the throttle."""
    s, kappa = track.grid(ds)
    alpha, camber = np.full_like(s, ctl.alpha_deg), np.full_like(s, ctl.camber)
    head = np.zeros_like(s)
    v = np.full_like(s, 50.0)
    for _ in range(iterations):  # speed <-> Reynolds number
        cl, cd = wing_coefficients_at(car, plant, alpha, camber, v)
        cd_accel = None
        if drs_open is not None:
            total = car.body_cda / car.wing_area + cd  # the whole car's drag area over the wing's area
            cd_accel = np.where(drs_open, cd - DRS_DRAG_FACTOR * total, cd)
        v, _ = speed_profile(car, s, kappa, cl, cd, head, track.closed, 20.0, cd_accel=cd_accel)
    return float(lap_times(s, v)[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", default=str(compose().aero.table_csv))  # the plant the pipeline uses
    ap.add_argument("--reference", default=str(TRACKS / "reference_laptimes.csv"))
    ap.add_argument("--out", default=str(REPO / "reports" / "lap_reference"))
    args = ap.parse_args()
    plant = XfoilTableAero.from_csv(args.table)
    car = vehicle_from_conf("f1", plant)
    ref = read_reference(Path(args.reference))
    fixed = ControllerConfig(kind="fixed")
    drs_cfg = ControllerConfig(kind="drs")
    smoothing = float(compose("track=circuit").track.smoothing_m)
    out = Path(args.out)

    rows = []
    for name in ref[ref["kind"] == "lap"]["name"]:
        track = T.from_csv(TRACKS / "racelines" / f"{name}.csv", smoothing_m=smoothing, name=name)
        result = simulate_lap(track, car, build_controller(fixed, plant, car, track), plant, SimConfig(method="qss"))
        lap = result.metrics["lap_time_s"]
        s, _ = track.grid(5.0)
        drs_open = np.array(
            [track.max_abs_curvature_ahead(si, drs_cfg.drs_lookahead_m) < drs_cfg.drs_kappa_open for si in s]
        )
        base = qss_lap(car, plant, track, fixed)
        gain = base - qss_lap(car, plant, track, fixed, drs_open)
        mine = ref[ref["name"] == name]

        def sel(kind, mine=mine):
            return mine[mine["kind"] == kind]["value"]

        ref_lap = float(sel("lap").iloc[0])
        rows.append(
            {
                "kind": "lap",
                "name": name,
                "reference": ref_lap,
                "model": lap,
                "error_pct": 100 * (lap / ref_lap - 1),
                "v_max_kmh": result.metrics["v_max_kmh"],
                "v_max_ref_kmh": float(sel("v_max").iloc[0]) if len(sel("v_max")) else math.nan,
                "drs_gain_s": gain,
                "drs_gain_ref_s": float(sel("drs_gain").iloc[0]) if len(sel("drs_gain")) else math.nan,
                "drs_open_share": float(drs_open.mean()),
            }
        )
    for name, value in ref[ref["kind"] == "circle"][["name", "value"]].itertuples(index=False):
        radius = float(name.lstrip("R"))
        v = circle_speed(car, plant, radius, fixed) * 3.6
        rows.append(
            {"kind": "circle", "name": name, "reference": float(value), "model": v, "error_pct": 100 * (v / value - 1)}
        )
    table = pd.DataFrame(rows)
    laps, circles = table[table["kind"] == "lap"], table[table["kind"] == "circle"]
    summary = {
        "lap_error_pct_max_abs": float(laps["error_pct"].abs().max()),
        "lap_error_pct_mean": float(laps["error_pct"].mean()),
        "lap_error_pct_mean_abs": float(laps["error_pct"].abs().mean()),
        "circle_error_pct_max_abs": float(circles["error_pct"].abs().max()),
        "drs_gain_ratio_mean": float((laps["drs_gain_s"] / laps["drs_gain_ref_s"]).mean()),
    }
    summary["passed"] = bool(
        summary["lap_error_pct_max_abs"] <= TARGET_LAP_PCT
        and abs(summary["lap_error_pct_mean"]) <= TARGET_MEAN_PCT
        and summary["circle_error_pct_max_abs"] <= TARGET_CIRCLE_PCT
        and 1 / 3 <= summary["drs_gain_ratio_mean"] <= 3
    )
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(table.round(3).to_string(index=False))
    print(
        f"laps: max |error| {summary['lap_error_pct_max_abs']:.2f} % (target {TARGET_LAP_PCT}), mean "
        f"{summary['lap_error_pct_mean']:+.2f} % (target +-{TARGET_MEAN_PCT}); circles: max |error| "
        f"{summary['circle_error_pct_max_abs']:.2f} % (target {TARGET_CIRCLE_PCT}); DRS gain / TUM's "
        f"{summary['drs_gain_ratio_mean']:.2f} (same order: 1/3..3); passed: {summary['passed']}"
    )
    write_json(out / "lap_reference.json", {"rows": table.to_dict(orient="records"), "summary": summary})
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
    for ax, part, target in ((axes[0], laps, TARGET_LAP_PCT), (axes[1], circles, TARGET_CIRCLE_PCT)):
        ax.bar(part["name"], part["error_pct"], color="tab:blue")
        for sign in (-1, 1):
            ax.axhline(sign * target, color="tab:red", ls="--", lw=1)
        ax.axhline(0, color="k", lw=0.8)
        ax.set_ylabel("model vs TUM [%]")
    axes[0].set_title("lap time (F1 car, racing line)")
    axes[1].set_title("steady cornering speed")
    save_figure(out / "lap_reference.png", fig)
    print(f"wrote {out / 'lap_reference.json'} and {out / 'lap_reference.png'}")


if __name__ == "__main__":
    main()
