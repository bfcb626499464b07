"""How accurate must the ROM be for a given lap-time loss? QSS laps of the F1 car on two circuits with the
objective, predictive (and curvature) controllers deciding with a degraded copy of the plant (CL (1 + b) + smooth
noise, CD (1 + b) + smooth noise, seeded: aerorom.simulation.sensitivity.DegradedAero), against the perfect decider
(the plant).
With --envelope it also drives every circuit in tracks/racelines with both vehicles and reports the share of the
controller's queries outside the wing dataset's envelope (the wing ROM's). Prints tables; writes JSON + a plot.

    python benchmarks/lap_sensitivity.py [--circuits Spielberg Montreal] [--out reports/lap_sensitivity]
        [--controllers objective predictive curvature] [--envelope] [--table data/processed/wing/all.csv]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from threadpoolctl import threadpool_limits

from aerorom.apps import compose, vehicle_from_conf
from aerorom.config import to_schema
from aerorom.io import save_figure, write_json
from aerorom.simulation.aero import AeroModel, XfoilTableAero
from aerorom.simulation.control import ControllerConfig, build_controller
from aerorom.simulation.lap import SimConfig, simulate_lap
from aerorom.simulation.sensitivity import DegradedAero, model_error
from aerorom.simulation.track import Track, TrackConfig, build_track
from aerorom.simulation.vehicle import Vehicle

REPO = Path(__file__).resolve().parents[1]

# the lap metrics of run_sensitivity's rows
LAP_KEYS = tuple(
    "lap_time_s energy_propulsive_kj energy_wing_drag_kj energy_wing_drag_believed_kj belief_downforce_err_mean_n "
    "belief_drag_err_mean_n".split()
)


@dataclass(frozen=True)
class Case:
    """One decider accuracy: relative biases and smooth-noise amplitudes (absolute CL, CD units)."""

    label: str
    cl_bias: float = 0.0
    cd_bias: float = 0.0
    cl_noise: float = 0.0
    cd_noise: float = 0.0


DEFAULT_CASES = (
    Case("perfect"),
    Case("CL -20%", cl_bias=-0.2),
    Case("CL -10%", cl_bias=-0.1),
    Case("CL +10%", cl_bias=0.1),
    Case("CL +20%", cl_bias=0.2),
    Case("CD -30%", cd_bias=-0.3),
    Case("CD +30%", cd_bias=0.3),
    Case("noise CL 0.05 CD 0.002", cl_noise=0.05, cd_noise=0.002),
    Case("noise CL 0.15 CD 0.006", cl_noise=0.15, cd_noise=0.006),
)


def run_sensitivity(
    plant: AeroModel,
    vehicle: Vehicle,
    tracks: Iterable[Track],
    controllers: Iterable[ControllerConfig],
    cases: Iterable[Case] = DEFAULT_CASES,
    sim: SimConfig | None = None,
    seed: int = 0,
) -> list[dict]:
    """One row per (track, controller, case): lap time and energies, and their change against the perfect decider
    (the first case should be the perfect one; it is added if missing)."""
    sim = sim or SimConfig(method="qss", compare_fixed=False)
    cases = list(cases)
    if not cases or cases[0] != Case("perfect"):
        cases = [Case("perfect")] + [c for c in cases if c != Case("perfect")]
    controllers = list(controllers)
    c0 = controllers[0]
    box = {
        "alpha_deg": (c0.alpha_min_deg, c0.alpha_max_deg),
        "camber": (c0.camber_min, c0.camber_max),
        "re": (max(plant.envelope["re"][0], 2e5), min(plant.envelope["re"][1], 1.2e6)),
    }
    deciders = {c.label: DegradedAero(plant, c.cl_bias, c.cd_bias, c.cl_noise, c.cd_noise, seed) for c in cases}
    errors = {label: model_error(d, plant, box) for label, d in deciders.items()}
    rows = []
    for track in tracks:
        for cfg in controllers:
            ref = None
            for case in cases:
                ctl = build_controller(cfg, deciders[case.label], vehicle, track)
                m = simulate_lap(track, vehicle, ctl, plant, sim, seed=seed).metrics
                row = {"track": track.name, "controller": cfg.kind, **asdict(case), **errors[case.label]}
                row.update({k: m[k] for k in LAP_KEYS})
                if ref is None:
                    ref = row
                row["d_lap_time_s"] = row["lap_time_s"] - ref["lap_time_s"]
                row["d_lap_time_pct"] = 100.0 * row["d_lap_time_s"] / ref["lap_time_s"]
                row["d_energy_propulsive_kj"] = row["energy_propulsive_kj"] - ref["energy_propulsive_kj"]
                rows.append(row)
    return rows


def format_table(rows: list[dict]) -> str:
    head = (
        f"{'track':<10} {'controller':<10} {'case':<24} {'CL rmse':>7} {'CD rel':>6} {'lap [s]':>8} "
        f"{'dlap [s]':>8} {'dlap %':>7} {'dE_prop [kJ]':>12} {'E_wing true/believed [kJ]':>26}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(
            f"{r['track']:<10} {r['controller']:<10} {r['label']:<24} {r['cl_rmse']:>7.3f} {r['cd_rel_rmse']:>6.2f} "
            f"{r['lap_time_s']:>8.3f} {r['d_lap_time_s']:>+8.3f} {r['d_lap_time_pct']:>+7.3f} "
            f"{r['d_energy_propulsive_kj']:>+12.1f} "
            f"{r['energy_wing_drag_kj']:>12.1f} / {r['energy_wing_drag_believed_kj']:<11.1f}"
        )
    return "\n".join(lines)


def plot_sensitivity(rows: list[dict], path: str | Path) -> Path:
    """Lap-time change against the decider's CL and CD bias (one line per track x controller), noise cases as
    markers at their CL RMS error."""
    fig, axes = plt.subplots(1, 3, figsize=(14, 4), sharey=True)
    groups = sorted({(r["track"], r["controller"]) for r in rows})
    for track, kind in groups:
        g = [r for r in rows if r["track"] == track and r["controller"] == kind]
        label = f"{track} / {kind}"
        for ax, key in ((axes[0], "cl_bias"), (axes[1], "cd_bias")):
            other = "cd_bias" if key == "cl_bias" else "cl_bias"
            pts = sorted(
                (r[key], r["d_lap_time_s"]) for r in g if r[other] == 0 and r["cl_noise"] == 0 and r["cd_noise"] == 0
            )
            if pts:
                ax.plot(*zip(*[(100 * x, y) for x, y in pts]), marker="o", label=label)
        noisy = [(r["cl_rmse"], r["d_lap_time_s"]) for r in g if r["cl_noise"] > 0 or r["cd_noise"] > 0]
        axes[2].plot(*zip(*sorted([(0.0, 0.0)] + noisy)), marker="s", label=label)
    axes[0].set_xlabel("decider CL bias [%]")
    axes[1].set_xlabel("decider CD bias [%]")
    axes[2].set_xlabel("decider smooth noise: CL RMS error [-]")
    axes[0].set_ylabel("lap time change vs perfect decider [s]")
    for ax in axes:
        ax.axhline(0.0, color="0.6", lw=0.8)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Lap-time sensitivity to the controller's aero-model error (plant: XFOIL table)")
    out = save_figure(path, fig)
    plt.close(fig)
    return out


def envelope_survey(
    decider: AeroModel,
    plant: AeroModel,
    vehicles: dict[str, Vehicle],
    tracks: Iterable[Track],
    controller: ControllerConfig,
    sim: SimConfig | None = None,
) -> list[dict]:
    """Per (vehicle, track): the controller's share of queries outside the decider's envelope, and the Re range."""
    sim = sim or SimConfig(method="qss", compare_fixed=False)
    rows = []
    tracks = list(tracks)
    for name, vehicle in vehicles.items():
        for track in tracks:
            ctl = build_controller(controller, decider, vehicle, track)
            r = simulate_lap(track, vehicle, ctl, plant, sim)
            rows.append(
                {
                    "vehicle": name,
                    "track": track.name,
                    "rom_out_of_envelope_frac": r.metrics["rom_out_of_envelope_frac"],
                    "re_min": float(r.trace["re"].min()),
                    "re_max": float(r.trace["re"].max()),
                    "lap_time_s": r.metrics["lap_time_s"],
                }
            )
    return rows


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
