"""Speed of the lap simulation pieces (figures, not pass/fail): controller step (mean, p99), a QSS lap of a ~5 km
circuit (target <= 50 ms per 5 km), the oracle's lap (target <= 1 s), an ODE lap; with --2026 the 2026 car's QSS
laps (two flapped wings: target <= 80 ms per 5 km, its oracle <= 2 s). Wall and CPU time are both
printed: the project machine is shared, so wall time under load overstates what an idle core does. Without a
trained ROM (--model missing) the controllers decide with the XFOIL table. With several circuits the QSS laps
(fixed wing, oracle) are timed on each; the controller steps, the predictive lap and the ODE laps on the first.

    python benchmarks/lap_speed.py [--circuit Sakhir [Budapest ...]] [--model models/iteration2] [--repeats 5]
        [--no-ode] [--2026]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from aerorom.apps import compose, vehicle_from_conf
from aerorom.simulation import simulate_lap
from aerorom.simulation import track as T
from aerorom.simulation.aero import RomAero, XfoilTableAero
from aerorom.simulation.control import ControllerConfig, Observation, build_controller
from aerorom.simulation.lap import SimConfig

REPO = Path(__file__).resolve().parents[1]


def timed(fn, repeats):
    wall, cpu = [], []
    for _ in range(repeats):
        w, c = time.perf_counter(), time.process_time()
        out = fn()
        wall.append(time.perf_counter() - w)
        cpu.append(time.process_time() - c)
    return out, min(wall), statistics.median(wall), min(cpu)


def qss_laps(track, car, rom, plant, repeats: int) -> None:
    """The QSS lap of one circuit with the fixed wing (per 5 km, the issue's target) and with the oracle."""
    per_5km = 5e3 / track.length
    print(f"circuit {track.name}: {track.length / 1e3:.2f} km, F1 car; deciding aero: {rom.name}")
    fixed = build_controller(ControllerConfig(kind="fixed"), rom, car, track)
    res, wmin, wmed, cpu = timed(lambda: simulate_lap(track, car, fixed, plant, SimConfig(method="qss")), repeats)
    print(
        f"QSS lap, fixed wing: {res.metrics['lap_time_s']:.3f} s lap; "
        f"wall min {wmin * 1e3:.1f} ms = {wmin * 1e3 * per_5km:.1f} ms per 5 km, median {wmed * 1e3:.1f} ms; "
        f"CPU {cpu * 1e3:.1f} ms = {cpu * 1e3 * per_5km:.1f} ms per 5 km  (target <= 50 ms per 5 km)"
    )
    oracle = build_controller(ControllerConfig(kind="oracle"), plant, car, track)
    res, wmin, wmed, cpu = timed(
        lambda: simulate_lap(track, car, oracle, plant, SimConfig(method="qss")), max(1, repeats // 2)
    )
    print(
        f"QSS lap, oracle: {res.metrics['lap_time_s']:.3f} s lap; wall min {wmin * 1e3:.0f} ms, "
        f"CPU {cpu * 1e3:.0f} ms  (target <= 1 s per lap)"
    )


def qss_laps_2026(tracks, repeats: int) -> None:
    """The 2026 car (vehicle=f1_2026: front and rear flapped S1223 wings, the section's table the plant of both):
    its QSS lap at Corner Mode and with two_mode, per 5 km, and its oracle's lap, on each circuit."""
    from aerorom.config import to_schema
    from aerorom.simulation.vehicle import VehicleConfig, build_vehicle

    groups = compose("experiment=aa2026_two_mode")
    plant = XfoilTableAero.from_csv(REPO / groups.aero.table_csv)
    car = build_vehicle(to_schema(groups.vehicle, VehicleConfig, "vehicle"), plant)
    base = to_schema(groups.controller, ControllerConfig, "controller")
    for track in tracks:
        per_5km = 5e3 / track.length
        for kind, target in (("fixed", "<= 80 ms per 5 km"), ("two_mode", "<= 80 ms per 5 km"), ("oracle", "<= 2 s")):
            ctl = build_controller(dataclasses.replace(base, kind=kind), plant, car, track)
            n = repeats if kind != "oracle" else max(1, repeats // 2)
            res, wmin, wmed, cpu = timed(
                lambda ctl=ctl, track=track: simulate_lap(track, car, ctl, plant, SimConfig(method="qss")), n
            )
            lap, km = res.metrics["lap_time_s"], track.length / 1e3
            print(
                f"2026 car, {track.name} {km:.2f} km, QSS lap {kind}: {lap:.3f} s lap; wall min {wmin * 1e3:.0f} ms "
                f"= {wmin * 1e3 * per_5km:.0f} ms per 5 km, CPU {cpu * 1e3:.0f} ms (target {target})"
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--circuit", nargs="+", default=["Sakhir"], help="raceline name(s) in --tracks-dir")
    ap.add_argument("--model", default=str(REPO / "models" / "iteration2"))
    ap.add_argument("--table", default=str(compose().aero.table_csv))  # the plant the pipeline uses
    ap.add_argument("--tracks-dir", default=str((REPO / ".." / "shared" / "tracks").resolve()))
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-ode", action="store_true", help="skip the ODE laps")
    ap.add_argument("--2026", dest="car_2026", action="store_true", help="only the 2026 car's QSS laps")
    args = ap.parse_args()

    plant = XfoilTableAero.from_csv(args.table)
    rom = RomAero.load(args.model) if Path(args.model).is_dir() else plant
    car = vehicle_from_conf("f1", plant)
    smoothing = float(compose("track=circuit").track.smoothing_m)
    tracks = [
        T.from_csv(Path(args.tracks_dir) / "racelines" / f"{name}.csv", smoothing_m=smoothing, name=name)
        for name in args.circuit
    ]
    if args.car_2026:
        qss_laps_2026(tracks, args.repeats)
        return
    for track in tracks:
        qss_laps(track, car, rom, plant, args.repeats)
    track = tracks[0]

    # controller step: every decision of a lap's worth of observations, ROM-decided
    for kind in ("objective", "predictive"):
        ctl = build_controller(ControllerConfig(kind=kind), rom, car, track)
        rng = np.random.default_rng(0)
        s = rng.uniform(0, track.length, 3000)
        v = rng.uniform(20, 90, 3000)
        steps, cpu_steps = [], []
        alpha, camber = 15.0, 0.02
        with threadpool_limits(limits=1, user_api="blas"):
            for si, vi in zip(s, v):
                t0, c0 = time.perf_counter(), time.thread_time()
                d = ctl.decide(Observation(float(si), float(vi), float(vi), alpha, camber), 0.04)
                steps.append(time.perf_counter() - t0)
                cpu_steps.append(time.thread_time() - c0)
                alpha, camber = d.alpha_deg, d.shape
        ms, cpu_ms = np.array(steps) * 1e3, np.array(cpu_steps) * 1e3
        print(
            f"controller step ({kind}, ROM, {ctl.cfg.grid_alpha}x{ctl.cfg.grid_camber} grid): "
            f"wall mean {ms.mean():.3f} ms, "
            f"median {np.median(ms):.3f} ms, p99 {np.percentile(ms, 99):.3f} ms; "
            f"CPU p99 {np.percentile(cpu_ms, 99):.3f} ms  "
            f"(target p99 <= 1 ms)"
        )

    fixed = build_controller(ControllerConfig(kind="fixed"), rom, car, track)
    pred = build_controller(ControllerConfig(kind="predictive"), rom, car, track)
    res, wmin, wmed, cpu = timed(
        lambda: simulate_lap(track, car, pred, plant, SimConfig(method="qss")), max(1, args.repeats // 2)
    )
    print(f"QSS lap, predictive (ROM): {res.metrics['lap_time_s']:.3f} s lap; wall min {wmin:.2f} s, CPU {cpu:.2f} s")
    for ctl in () if args.no_ode else (fixed, pred):
        res, wmin, wmed, cpu = timed(lambda ctl=ctl: simulate_lap(track, car, ctl, plant, SimConfig(method="ode")), 1)
        m = res.metrics
        print(
            f"ODE lap, {ctl.cfg.kind}: {m['lap_time_s']:.3f} s lap; "
            f"wall {wmin:.2f} s, CPU {cpu:.2f} s  (target <= 5 s); "
            f"controller p99 {m['controller_step_p99_ms']:.3f} ms, "
            f"energy balance error {m['energy_balance_error_frac']:.1e}"
        )


if __name__ == "__main__":
    main()
