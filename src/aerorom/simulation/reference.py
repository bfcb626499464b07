"""The F1 car against TUM's laptime-simulation: lap times, steady cornering speeds on circles and the DRS gain.

The reference figures are ``reference_laptimes.csv`` beside the racing lines (columns ``kind`` = lap | v_max |
drs_gain | circle, ``name``, ``value``). Targets: every lap within 2 %, their mean within 1.5 %, circles within 3 %,
the DRS gain of the same order. One car, no per-track tuning; the ``aerorom-reference`` app gives it the pipeline's
F1 car (conf/vehicle/f1.yaml) and circuits as the pipeline loads them (conf/track/circuit.yaml).

DRS: TUM lowers the car's drag area c_w_a by 17 % in its official zones, on the throttle only. Here the zones are
where the project's ``drs`` controller opens (no |kappa| above drs_kappa_open within drs_lookahead_m), so there are
more of them than the official ones: the gain is compared for its order of magnitude only.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from aerorom.io import save_figure, write_json
from aerorom.simulation import track as T
from aerorom.simulation.aero import AeroModel, shape_input
from aerorom.simulation.control import ControllerConfig, actuator, build_controller
from aerorom.simulation.lap import SimConfig, simulate_lap
from aerorom.simulation.qss import lap_times, speed_profile, wing_coefficients_at
from aerorom.simulation.vehicle import Vehicle

DRS_DRAG_FACTOR = 0.17  # TUM: c_w_a is 17 % lower with the DRS open
TARGET_LAP_PCT, TARGET_MEAN_PCT, TARGET_CIRCLE_PCT = 2.0, 1.5, 3.0
REFERENCE_COLUMNS = ("kind", "name", "value")


def read_reference(path: str | os.PathLike) -> pd.DataFrame:
    """TUM's figures (``kind``, ``name``, ``value``; ``#`` comments); a missing file or column is named."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no reference lap times at {path} (paths.tracks_dir/reference_laptimes.csv)")
    frame = pd.read_csv(path, comment="#")
    if missing := [c for c in REFERENCE_COLUMNS if c not in frame.columns]:
        raise ValueError(f"{path}: reference lap times lack column(s) {', '.join(missing)}")
    return frame


def circle_speed(car: Vehicle, plant: AeroModel, radius: float, ctl: ControllerConfig) -> float:
    """Steady cornering speed (m/s) on a circle of ``radius`` (m) with the wing fixed at ``ctl``'s setting, its CL
    taken at the Reynolds number of that speed (fixed-point iteration)."""
    v = v_new = 50.0
    setting = np.array([ctl.alpha_deg]), np.array([actuator(ctl, shape_input(plant)).position])
    for _ in range(20):
        cl, _ = wing_coefficients_at(car, plant, *setting, np.array([v]))
        v_new = float(car.cornering_speed_limit(1.0 / radius, car.wing_area * float(cl[0])))
        if abs(v_new - v) < 1e-6 * v:
            break
        v = v_new
    return v_new


def qss_lap(
    car: Vehicle,
    plant: AeroModel,
    track: T.Track,
    ctl: ControllerConfig,
    drs_open: np.ndarray | None = None,
    ds: float = 5.0,
    iterations: int = 5,
) -> float:
    """Fixed-wing QSS lap time (s) on a ``ds`` (m) grid; with ``drs_open`` (bool per grid node) the whole car's drag
    area is 17 % lower there on the throttle, as TUM models its DRS."""
    s, kappa = track.grid(ds)
    alpha, shape = np.full_like(s, ctl.alpha_deg), np.full_like(s, actuator(ctl, shape_input(plant)).position)
    head = np.zeros_like(s)
    v = np.full_like(s, 50.0)
    for _ in range(iterations):  # speed <-> Reynolds number
        cl, cd = wing_coefficients_at(car, plant, alpha, shape, v)
        cd_accel = None
        if drs_open is not None:
            total = car.body_cda / car.wing_area + cd  # the whole car's drag area over the wing's area
            cd_accel = np.where(drs_open, cd - DRS_DRAG_FACTOR * total, cd)
        v, _ = speed_profile(car, s, kappa, cl, cd, head, track.closed, 20.0, cd_accel=cd_accel)
    return float(lap_times(s, v)[-1])


def reference_table(
    car: Vehicle, plant: AeroModel, reference: pd.DataFrame, racelines_dir: str | os.PathLike, smoothing_m: float
) -> pd.DataFrame:
    """One row per reference lap (``racelines_dir/<name>.csv``) and circle: this model's figure beside TUM's.

    Laps: lap time (s) with the fixed wing (the pipeline's QSS solver), ``error_pct``, top speed (km/h) and the DRS
    gain (s) beside TUM's, the share of the lap with the DRS open. Circles (``name`` ``R<radius m>``): the steady
    cornering speed (km/h).
    """
    fixed, drs_cfg = ControllerConfig(kind="fixed"), ControllerConfig(kind="drs")
    rows: list[dict[str, Any]] = []
    for name in reference[reference["kind"] == "lap"]["name"]:
        track = T.from_csv(Path(racelines_dir) / f"{name}.csv", smoothing_m=smoothing_m, name=name)
        result = simulate_lap(track, car, build_controller(fixed, plant, car, track), plant, SimConfig(method="qss"))
        lap = result.metrics["lap_time_s"]
        s, _ = track.grid(5.0)
        drs_open = np.array(
            [track.max_abs_curvature_ahead(si, drs_cfg.drs_lookahead_m) < drs_cfg.drs_kappa_open for si in s]
        )
        gain = qss_lap(car, plant, track, fixed) - qss_lap(car, plant, track, fixed, drs_open)
        mine = reference[reference["name"] == name]

        def first(kind: str, mine: pd.DataFrame = mine) -> float:  # NaN where TUM gives no such figure
            values = mine[mine["kind"] == kind]["value"]
            return float(values.iloc[0]) if len(values) else math.nan

        rows.append(
            {
                "kind": "lap",
                "name": name,
                "reference": first("lap"),
                "model": lap,
                "error_pct": 100 * (lap / first("lap") - 1),
                "v_max_kmh": result.metrics["v_max_kmh"],
                "v_max_ref_kmh": first("v_max"),
                "drs_gain_s": gain,
                "drs_gain_ref_s": first("drs_gain"),
                "drs_open_share": float(drs_open.mean()),
            }
        )
    for name, value in reference[reference["kind"] == "circle"][["name", "value"]].itertuples(index=False):
        v = circle_speed(car, plant, float(str(name).lstrip("R")), fixed) * 3.6
        rows.append(
            {"kind": "circle", "name": name, "reference": float(value), "model": v, "error_pct": 100 * (v / value - 1)}
        )
    return pd.DataFrame(rows)


def summarise(table: pd.DataFrame) -> dict[str, Any]:
    """The headline errors (%) of :func:`reference_table` and whether every target holds (``passed``)."""
    laps, circles = table[table["kind"] == "lap"], table[table["kind"] == "circle"]
    summary: dict[str, Any] = {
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
    return summary


def summary_line(summary: dict[str, Any]) -> str:
    return (
        f"laps: max |error| {summary['lap_error_pct_max_abs']:.2f} % (target {TARGET_LAP_PCT}), mean "
        f"{summary['lap_error_pct_mean']:+.2f} % (target +-{TARGET_MEAN_PCT}); circles: max |error| "
        f"{summary['circle_error_pct_max_abs']:.2f} % (target {TARGET_CIRCLE_PCT}); DRS gain / TUM's "
        f"{summary['drs_gain_ratio_mean']:.2f} (same order: 1/3..3); passed: {summary['passed']}"
    )


def write_reference(out_dir: str | os.PathLike, table: pd.DataFrame, summary: dict[str, Any]) -> list[Path]:
    """``lap_reference.json`` (rows and summary) and ``lap_reference.png`` (the errors against the targets)."""
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    files = [write_json(out / "lap_reference.json", {"rows": table.to_dict(orient="records"), "summary": summary})]
    laps, circles = table[table["kind"] == "lap"], table[table["kind"] == "circle"]
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
    for ax, part, target in ((axes[0], laps, TARGET_LAP_PCT), (axes[1], circles, TARGET_CIRCLE_PCT)):
        ax.bar(part["name"], part["error_pct"], color="tab:blue")
        for sign in (-1, 1):
            ax.axhline(sign * target, color="tab:red", ls="--", lw=1)
        ax.axhline(0, color="k", lw=0.8)
        ax.set_ylabel("model vs TUM [%]")
    axes[0].set_title("lap time (F1 car, racing line)")
    axes[1].set_title("steady cornering speed")
    files.append(save_figure(out / "lap_reference.png", fig))
    plt.close(fig)
    return files
