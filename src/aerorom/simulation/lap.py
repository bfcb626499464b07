"""One lap, either method, as a LapResult: metrics (the contract's keys) and a trace over distance.

:func:`simulate_lap` picks the solver: a feedback controller drives the QSS passes (:mod:`.qss`) or the ODE
(:mod:`.ode`, on the QSS plan's braking points); ``controller=oracle`` (an :class:`~.control.OracleSpec`) is solved
by the oracle's own passes (:mod:`.oracle`, QSS only).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits

from aerorom.config import require
from aerorom.simulation.aero import AeroModel, check_same_shape, shape_input
from aerorom.simulation.control import OracleSpec, WingController
from aerorom.simulation.ode import TRACE_FIELDS, simulate_ode
from aerorom.simulation.oracle import solve_oracle
from aerorom.simulation.qss import front_coefficients_at, solve_qss, wing_coefficients_at
from aerorom.simulation.record import ControlLog, QssLap
from aerorom.simulation.track import Track
from aerorom.simulation.vehicle import AIR_KINEMATIC_VISCOSITY, Vehicle
from aerorom.simulation.wind import Wind, WindConfig, build_wind

PLAN_DS_M = 1.0  # the ODE driver plans its braking on the track's own 1 m curvature grid
#: The trace's columns of a car with a front wing, beside TRACE_FIELDS: its flap [deg] and 3D coefficients (then
#: the aero balance balance_front_pct [% of the downforce on the front axle], Corner Mode's balance_ref_pct at the
#: same Reynolds numbers, and the two_mode zones, zone: 1 or 0)
FRONT_FIELDS = ("front_flap_deg", "cl_front_wing", "cd_front_wing")
METRIC_KEYS = tuple(
    (
        "lap_time_s energy_drag_kj energy_wing_drag_kj energy_propulsive_kj v_max_kmh v_min_kmh "
        "controller_step_mean_ms controller_step_p99_ms rom_out_of_envelope_frac "
        # what the controller's aero model believed the wing made, against what the plant made (see belief_metrics)
        "belief_downforce_err_mean_n belief_downforce_err_max_n belief_drag_err_mean_n belief_drag_err_max_n "
        "energy_wing_drag_believed_kj"
    ).split()
)


@dataclass
class SimConfig:
    """Schema of the `sim` config group."""

    method: str = "ode"  # ode | qss
    control_period_s: float = 0.04  # controller sample-and-hold period
    ds_m: float = 5.0  # QSS node spacing
    rtol: float = 1e-5  # ODE relative tolerance
    start_speed_mps: float = 20.0  # open tracks (the sprint); closed circuits are flying laps
    trials: int = 1  # repeated laps with different wind seeds (wind enabled); metrics are their mean
    compare_fixed: bool = True  # the app also runs the fixed-wing baseline for the comparison plot
    wind: WindConfig = field(default_factory=WindConfig)

    def __post_init__(self):
        require(self.method in ("ode", "qss"), f"sim.method must be ode|qss, got {self.method!r}")
        require(
            math.isfinite(self.control_period_s) and 1e-3 <= self.control_period_s <= 0.5,
            f"sim.control_period_s must be in [0.001, 0.5] s, got {self.control_period_s}",
        )
        require(
            math.isfinite(self.ds_m) and 0.25 <= self.ds_m <= 20, f"sim.ds_m must be in [0.25, 20] m, got {self.ds_m}"
        )
        require(0 < self.rtol < 1e-2, f"sim.rtol must be in (0, 1e-2), got {self.rtol}")
        require(
            math.isfinite(self.start_speed_mps) and 0 < self.start_speed_mps < 150,
            f"sim.start_speed_mps must be in (0, 150), got {self.start_speed_mps}",
        )
        require(1 <= self.trials <= 100, f"sim.trials must be in [1, 100], got {self.trials}")


@dataclass
class LapResult:
    metrics: dict
    trace: pd.DataFrame
    method: str
    track: str
    controller: str
    shape: str  # the trace's column of the wing's shape setting: camber, or flap_deg (a flapped wing)


def _qss_trace(lap: QssLap, vehicle: Vehicle) -> dict:
    """Forces and energies at the QSS nodes; per-segment forces make the energy sums telescope exactly."""
    s, v = lap.s, lap.v
    ds = np.diff(s)
    ax_seg = np.diff(v**2) / (2 * ds)
    air = v + lap.headwind
    clf, cdf = lap.front if lap.front is not None else (0.0, 0.0)
    f = vehicle.forces_along(v, air, lap.kappa, lap.cl_wing, lap.cd_wing, cl_front=clf, cd_front=cdf)._asdict()
    ax = np.append(ax_seg, ax_seg[-1] if not lap.closed else ax_seg[0])

    def mean_over_segment(x: np.ndarray) -> np.ndarray:
        # the passes' Heun steps integrate the resistances with the trapezoid rule: a segment's force balance
        # must use the same mean, or a coasting car (drag at the start node > the mean) shows drive it never had
        return np.append(0.5 * (x[:-1] + x[1:]), 0.5 * (x[-1] + x[1]) if lap.closed else x[-1])

    drag, rolling, wing_drag = (mean_over_segment(f[k]) for k in ("drag", "rolling", "wing_drag"))
    fx = vehicle.mass * ax + drag + rolling
    # a segment where the power unit gives nothing at either end (a car without power) had no drive: its force
    # balance's finite-difference noise (Heun steps take the end's drag at the predicted speed) is not drive energy
    drive = f["drive"]
    powered = np.maximum(drive, np.append(drive[1:], drive[1] if lap.closed else drive[-1])) > 0.0
    prop = np.where(powered, np.maximum(fx, 0.0), 0.0)

    def seg(x: np.ndarray) -> np.ndarray:  # a per-segment power's energy, summed from the start
        return np.concatenate([[0.0], np.cumsum(x[:-1] * ds)])

    front = {}
    if lap.front is not None:
        front = dict(zip(FRONT_FIELDS, (lap.front_flap_deg, *lap.front)))
        front["balance_front_pct"] = 100.0 * f["downforce_front"] / f["downforce"]
    return front | {
        "t": lap.t,
        "s": s,
        "n_m": np.zeros_like(s),
        "heading_error_rad": np.zeros_like(s),
        "v": v,
        "alpha_deg": lap.alpha_deg,
        "shape": lap.shape,
        "airspeed": air,
        "re": vehicle.reynolds(air) if lap.re_wing is None else lap.re_wing,  # the Re the wing's coefficients had
        "cl_wing": lap.cl_wing,
        "cd_wing": lap.cd_wing,
        "downforce_n": f["downforce"],
        "drag_n": f["drag"],
        "wing_drag_n": f["wing_drag"],
        "rolling_n": f["rolling"],
        "fx_n": fx,
        "fy_n": f["fy_need"],
        "ax": ax,
        "ay": v**2 * lap.kappa,
        "kappa": lap.kappa,
        "grip_usage": _qss_grip_usage(lap, vehicle, ax, fx),
        "e_prop_j": seg(prop),
        "e_brake_j": seg(np.maximum(-fx, 0.0)),
        "e_drag_j": seg(drag),
        "e_wing_drag_j": seg(wing_drag),
        "e_roll_j": seg(rolling),
    }


def _qss_grip_usage(lap: QssLap, vehicle: Vehicle, ax: np.ndarray, fx: np.ndarray) -> np.ndarray:
    """Grip used on each segment (ax [m/s^2], fx [N]: its acceleration and longitudinal force) at its start node or
    at its end node, whichever has less: the passes' Heun steps average the two ends' limits, so a segment is
    within the car's limits if it is within them at one end."""
    v, air = lap.v, lap.v + lap.headwind

    clf, cdf = lap.front if lap.front is not None else (np.zeros_like(v), np.zeros_like(v))

    def usage(k: np.ndarray) -> np.ndarray:  # every segment's usage at node k (its start or its end)
        forces = vehicle.forces_along(
            v[k], air[k], lap.kappa[k], lap.cl_wing[k], lap.cd_wing[k], ax, cl_front=clf[k], cd_front=cdf[k]
        )
        return vehicle.grip_usages(forces, fx)

    n = len(v)
    start = np.arange(n)
    end = np.append(start[1:], 1 if lap.closed else n - 1)
    at_start = usage(start)
    return np.where(at_start <= 1.0, at_start, np.minimum(at_start, usage(end)))


def _mean_over(values: np.ndarray, x: np.ndarray) -> float:
    """Trapezoid mean of values over x: distance, or time (the ODE trace's samples are spaced in time)."""
    return float(np.sum(0.5 * (values[1:] + values[:-1]) * np.diff(x)) / max(x[-1] - x[0], 1e-9))


def lap_metrics(trace: pd.DataFrame, log: ControlLog, vehicle: Vehicle) -> dict:
    """The contract's metrics plus diagnostics (energy balance, grip usage, entry/exit speeds)."""
    last = trace.iloc[-1]
    steps = np.asarray(log.step_s, dtype=float) * 1e3
    e_kin = 0.5 * vehicle.mass * (trace["v"].iloc[-1] ** 2 - trace["v"].iloc[0] ** 2)
    balance = last["e_prop_j"] - last["e_brake_j"] - last["e_drag_j"] - last["e_roll_j"] - e_kin
    return {
        "lap_time_s": float(last["t"]),
        "energy_drag_kj": float(last["e_drag_j"] / 1e3),
        "energy_wing_drag_kj": float(last["e_wing_drag_j"] / 1e3),
        "energy_propulsive_kj": float(last["e_prop_j"] / 1e3),
        "v_max_kmh": float(trace["v"].max() * 3.6),
        "v_min_kmh": float(trace["v"].min() * 3.6),
        "controller_step_mean_ms": float(steps.mean()) if steps.size else 0.0,
        "controller_step_p99_ms": float(np.percentile(steps, 99)) if steps.size else 0.0,
        "rom_out_of_envelope_frac": float(log.out_of_envelope / log.queries) if log.queries else 0.0,
        "energy_braking_kj": float(last["e_brake_j"] / 1e3),
        "energy_rolling_kj": float(last["e_roll_j"] / 1e3),
        "energy_powerunit_kj": float(last["e_prop_j"] / 1e3 / vehicle.cfg.drivetrain_efficiency),
        "energy_balance_error_frac": float(abs(balance) / max(last["e_prop_j"], 1.0)),
        "grip_usage_max": float(trace["grip_usage"].max()),
        "lateral_offset_max_m": float(trace["n_m"].abs().max()),
        "v_entry_kmh": float(trace["v"].iloc[0] * 3.6),
        "v_exit_kmh": float(trace["v"].iloc[-1] * 3.6),
        "downforce_mean_n": _mean_over(trace["downforce_n"].to_numpy(), trace["s"].to_numpy()),
        "controller_steps": int(steps.size),
    }


def belief_metrics(trace: pd.DataFrame, vehicle: Vehicle, decider: AeroModel) -> tuple[dict, np.ndarray, np.ndarray]:
    """What the controller's aero model believed the wing made along the trace against what the plant made: its
    section coefficients at the wing setting, airspeed and Reynolds number the car actually had (clipped into its
    envelope, as the controller's own queries are), through the plant's lifting-line correction.

    Returns the metrics (mean over time and max of the absolute error of the wing's downforce and drag [N], and the
    wing-drag energy the controller would have predicted [kJ]: the plant's energy plus the integral of the drag
    error over distance, so a decider equal to the plant predicts the plant's energy exactly) and the believed
    downforce and drag [N] along the trace."""
    air = trace["airspeed"].to_numpy()
    shape = trace[shape_input(decider)].to_numpy()  # the wing's shape setting: camber, or flap_deg
    cl2, cd2 = decider.coefficients(trace["alpha_deg"].to_numpy(), shape, trace["re"].to_numpy())
    cl3, cd3 = vehicle.wing_coefficients(cl2, cd2)
    qa = 0.5 * vehicle.rho * air * np.abs(air) * vehicle.wing_area
    df_b, dr_b = qa * np.asarray(cl3, dtype=float), qa * np.asarray(cd3, dtype=float)
    df_p, dr_p = qa * trace["cl_wing"].to_numpy(), trace["wing_drag_n"].to_numpy()
    if "front_flap_deg" in trace:  # a front wing: both wings' forces, each believed at its own Reynolds number
        # the airspeed of the Reynolds numbers the plant's coefficients were taken at, as for the rear wing
        air_re = trace["re"].to_numpy() * AIR_KINEMATIC_VISCOSITY / vehicle.wing_chord
        cl_f, cd_f = front_coefficients_at(vehicle, decider, trace["front_flap_deg"].to_numpy(), air_re)
        qa_f = 0.5 * vehicle.rho * air * np.abs(air) * vehicle.front_wing_area
        df_b, dr_b = df_b + qa_f * cl_f, dr_b + qa_f * cd_f
        df_p = df_p + qa_f * trace["cl_front_wing"].to_numpy()
    t, s = trace["t"].to_numpy(), trace["s"].to_numpy()
    e_df, e_dr = np.abs(df_b - df_p), np.abs(dr_b - dr_p)
    d_energy = float(np.sum(0.5 * ((dr_b - dr_p)[1:] + (dr_b - dr_p)[:-1]) * np.diff(s)))
    metrics = {
        "belief_downforce_err_mean_n": _mean_over(e_df, t),
        "belief_downforce_err_max_n": float(e_df.max()),
        "belief_drag_err_mean_n": _mean_over(e_dr, t),
        "belief_drag_err_max_n": float(e_dr.max()),
        "energy_wing_drag_believed_kj": float((trace["e_wing_drag_j"].iloc[-1] + d_energy) / 1e3),
    }
    return metrics, df_b, dr_b


def simulate_lap(
    track: Track,
    vehicle: Vehicle,
    controller: WingController | OracleSpec,
    plant_aero: AeroModel,
    sim: SimConfig | None = None,
    seed: int = 0,
    trial: int = 0,
    wind: Wind | None = None,
    progress: Callable[[float], None] | None = None,
) -> LapResult:
    """Simulate one lap of ``track`` with the controller deciding and ``plant_aero`` making the forces.

    Parameters
    ----------
    track : Track
        The track (curvature [1/m] over distance [m]); open (the sprint, from ``sim.start_speed_mps``) or closed
        (a flying lap).
    vehicle : Vehicle
        The car (SI units: mass [kg], power [W], aero areas [m^2]).
    controller : WingController or OracleSpec
        What sets the wing (from :func:`~aerorom.simulation.control.build_controller`): a feedback controller,
        deciding every ``sim.control_period_s`` [s], or the oracle (solved by its own passes; ``sim.method=qss`` only).
    plant_aero : AeroModel
        The wing section's real aerodynamics (the XFOIL table): what the car actually gets. Its shape input (camber,
        or flap_deg) must be the controller's aero model's; it names the trace's shape column.
    sim : SimConfig, optional
        Every numerical setting (solver, control period [s], node spacing [m], tolerances); defaults: SimConfig().
    seed, trial : int
        Seed of the wind ``sim.wind`` builds (trial: which of repeated laps).
    wind : Wind, optional
        A wind [m/s of headwind over distance and time] overriding the one ``sim.wind`` would build.
    progress : callable, optional
        Called with the distance covered [m] (the ODE, as it integrates).

    Returns
    -------
    LapResult
        The metrics (:data:`METRIC_KEYS` and diagnostics: times in s, energies in kJ, speeds in km/h) and the trace
        over distance (SI units per column).

    Raises
    ------
    ValueError
        The oracle with ``sim.method=ode``, an open track without a positive start speed, or a plant and a
        controller's aero model with different shape inputs (camber against flap_deg).
    CarStopped
        The car cannot keep moving (not enough power for the drag and rolling resistance).
    """
    sim = sim or SimConfig()
    shape = check_same_shape(plant_aero, controller.aero)
    if vehicle.has_front_wing and sim.method != "qss":
        raise ValueError(
            f"vehicle {vehicle.name!r} has a front wing: its laps are quasi-steady (sim.method=qss); the ODE drives "
            "single-wing cars"
        )
    if isinstance(controller, OracleSpec) and sim.method != "qss":
        raise ValueError(
            f"controller={controller.cfg.kind} exists only in the quasi-steady solver (it picks the best wing "
            "setting per QSS node, ignoring the actuator's rate limits): use sim.method=qss"
        )
    wind = wind or build_wind(sim.wind, track, seed, trial)
    # a lap is one serial control loop over tiny matrices: BLAS worker threads only add latency spikes
    with threadpool_limits(limits=1, user_api="blas"):
        if isinstance(controller, OracleSpec):
            plan = solve_oracle(track, vehicle, controller.cfg, plant_aero, wind, sim.ds_m, sim.start_speed_mps)
            return _result(_qss_trace(plan, vehicle), plan.log, vehicle, controller, sim, track, shape, plant_aero)
        if controller.track is not track:
            controller = controller.with_track(track)
        qss = sim.method == "qss"
        # the ODE's driver only needs the plan's braking points: one schedule pass is enough for it
        ds_m, iterations = (sim.ds_m, 2) if qss else (min(sim.ds_m, PLAN_DS_M), 1)
        plan = solve_qss(
            track, vehicle, controller, plant_aero, wind, ds_m, sim.control_period_s, sim.start_speed_mps, iterations
        )
        if qss:
            return _result(_qss_trace(plan, vehicle), plan.log, vehicle, controller, sim, track, shape, plant_aero)
        start = None if track.closed else sim.start_speed_mps
        lap = simulate_ode(
            track, vehicle, controller, plant_aero, wind, plan, sim.control_period_s, sim.rtol, start, progress
        )
        return _result(lap.trace, lap.log, vehicle, controller, sim, track, shape, plant_aero)


def _result(
    trace: dict,
    log: ControlLog,
    vehicle: Vehicle,
    controller,
    sim: SimConfig,
    track: Track,
    shape: str,
    plant: AeroModel,
) -> LapResult:
    """The LapResult of a solved lap: its trace as a frame (s first, the shape setting named ``shape``: camber or
    flap_deg; a front wing's columns after the rest), the metrics, the controller's belief."""
    fields = [*TRACE_FIELDS, *(k for k in (*FRONT_FIELDS, "balance_front_pct") if k in trace)]
    frame = pd.DataFrame({k: np.asarray(trace[k], dtype=float) for k in fields})
    frame = frame[["s"] + [c for c in frame.columns if c != "s"]].rename(columns={"shape": shape})
    metrics = lap_metrics(frame, log, vehicle)
    if vehicle.has_front_wing:
        frame["balance_ref_pct"] = _corner_balance(frame, vehicle, plant, controller.cfg)
        inside = controller.in_zone(frame["s"]) if isinstance(controller, WingController) else False
        frame["zone"] = np.where(inside, 1.0, 0.0)
        shift = (frame["balance_front_pct"] - frame["balance_ref_pct"]).abs()
        metrics["aero_balance_shift_max_pct"] = float(shift.max())
    belief, df_b, dr_b = belief_metrics(frame, vehicle, controller.aero)
    metrics.update(belief)
    frame["wing_downforce_believed_n"], frame["wing_drag_believed_n"] = df_b, dr_b
    return LapResult(metrics, frame, sim.method, track.name, controller.cfg.kind, shape)


def _corner_balance(frame: pd.DataFrame, vehicle: Vehicle, plant: AeroModel, cfg) -> np.ndarray:
    """Corner Mode's aero balance [%] at each airspeed of the trace: both flaps at their fixed settings (the
    controller config's flap_deg and front_flap_deg), the plant's coefficients at each wing's Reynolds number."""
    # at the Reynolds numbers the lap's coefficients were taken at (the solver's previous profile's), so a lap at
    # Corner Mode has a shift of 0
    air = frame["re"].to_numpy() * AIR_KINEMATIC_VISCOSITY / vehicle.wing_chord
    cl_r, _ = wing_coefficients_at(
        vehicle, plant, np.full(air.shape, cfg.alpha_deg), np.full(air.shape, cfg.flap_deg), air
    )
    cl_f, _ = front_coefficients_at(vehicle, plant, np.full(air.shape, cfg.front_flap_deg), air)
    return np.asarray(vehicle.balance(cl_f, cl_r), dtype=float)


def mean_metrics(results: list[LapResult]) -> dict:
    """Mean over trials (and the lap-time spread), for repeated laps with different wind seeds."""
    keys = results[0].metrics.keys()
    out = {k: float(np.mean([r.metrics[k] for r in results])) for k in keys}
    out["lap_time_s_std"] = float(np.std([r.metrics["lap_time_s"] for r in results]))
    out["trials"] = len(results)
    return out
