"""Quasi-steady-state lap solver (forward/backward passes, as OpenLAP and TUM's laptime-simulation do).

At every node the car is at a steady state: the cornering limit v_lim(s) is where the first axle's friction
ellipse is used up laterally (two-axle car, downforce at the airspeed); a backward pass brakes with what both
axles have left (plus drag and rolling resistance), then a forward pass accelerates with what power and the driven
axle leave, from the speeds actually driven, and follows the braking envelope where it meets it. Closed circuits
start both passes at the slowest corner and repeat the forward pass until the lap ends at its start speed (a
flying lap; a car that cannot hold it raises CarStopped). A solved lap is checked against the car's limits
(LimitViolation) before any metric is computed.

It is the fast evaluator and the ODE's cross-check; the ODE's driver also uses its envelope as the speed plan
(the braking points a driver knows for the car and the wing schedule it will run).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from aerorom.simulation.aero import AeroModel
from aerorom.simulation.control import Observation, WingController
from aerorom.simulation.track import Track
from aerorom.simulation.vehicle import Vehicle
from aerorom.simulation.wind import Wind

RE_ITERATIONS = 3  # speed <-> Reynolds-number fixed point (the wing's coefficients depend on the speed)
RE_TOLERANCE = 2e-3  # relative speed change that ends the Reynolds iteration
PREROLL_S = 3.0  # closed tracks: seconds of the lap's end the controller drives before the flying lap starts
SCHEDULE_ITERATIONS = 2  # speed profile <-> active wing schedule fixed point


FLYING_LAP_PASSES = 4  # closed tracks: forward passes allowed for the lap's end speed to meet its start speed
LIMIT_TOLERANCE = 0.02  # relative slack of the limits check (the passes' Heun steps average two nodes' limits)
LIMIT_SLACK_MPS2 = 0.05  # absolute slack of the limits check


class CarStopped(RuntimeError):
    """The car cannot keep moving (no power, too steep a loss): the message says where."""


class LimitViolation(RuntimeError):
    """A solved lap uses more grip or power than the car has (energy from nowhere): a solver bug, never a result."""


@dataclass
class ControlLog:
    """Every controller decision of a lap: when, where, what, how long it took, how many queries left the envelope."""

    t: list = field(default_factory=list)
    s: list = field(default_factory=list)
    alpha_deg: list = field(default_factory=list)
    camber: list = field(default_factory=list)
    step_s: list = field(default_factory=list)
    queries: int = 0
    out_of_envelope: int = 0

    def record(self, t, s, decision, seconds):
        self.t.append(t)
        self.s.append(s)
        self.alpha_deg.append(decision.alpha_deg)
        self.camber.append(decision.camber)
        self.step_s.append(seconds)
        self.queries += decision.queries
        self.out_of_envelope += decision.out_of_envelope


def timed_decision(controller: WingController, obs: Observation, dt: float):
    start = time.perf_counter()
    decision = controller.decide(obs, dt)
    return decision, time.perf_counter() - start


@dataclass
class QssLap:
    """Speed profile and the wing schedule it was computed with, on the solver's nodes."""

    s: np.ndarray
    v: np.ndarray
    t: np.ndarray
    alpha_deg: np.ndarray
    camber: np.ndarray
    headwind: np.ndarray
    cl_wing: np.ndarray
    cd_wing: np.ndarray
    v_limit: np.ndarray
    kappa: np.ndarray
    closed: bool
    log: ControlLog
    re_wing: np.ndarray | None = None  # the Reynolds number cl_wing/cd_wing were taken at (the previous profile's)

    @property
    def lap_time(self) -> float:
        return float(self.t[-1])


def wing_coefficients_at(vehicle: Vehicle, plant: AeroModel, alpha, camber, airspeed):
    """Plant 3D wing coefficients at the Reynolds number of each airspeed (clipped into the table)."""
    cl2, cd2 = plant.coefficients(alpha, camber, vehicle.reynolds(np.maximum(airspeed, 1.0)))
    return vehicle.wing_coefficients(cl2, cd2)


def _pass(ds, limit_at, vlim, order, v_first, where, heun=True):
    """One forward (or, with a braking limit over the reversed order, backward) pass in v^2: Heun steps (second
    order), or explicit Euler steps for a rough first profile. limit_at(i, v) is the acceleration (or deceleration)
    the car has at node i and speed v."""
    v = list(vlim)
    v[order[0]] = min(v_first, vlim[order[0]])
    two_ds = 2.0 * ds
    for i, j in zip(order[:-1], order[1:]):
        vi = v[i]
        a_i = limit_at(i, vi)
        u = vi * vi + two_ds * a_i
        if heun and u > 0.0:
            v_pred = min(math.sqrt(u), vlim[j])
            u = vi * vi + ds * (a_i + limit_at(j, v_pred))
        if u <= 0.0:
            raise CarStopped(
                f"the car stops at s={where[j]:.1f} m (not enough power to overcome drag and rolling resistance)"
            )
        vj = math.sqrt(u)
        if vj < v[j]:
            v[j] = vj
    return np.array(v)


def speed_profile(
    vehicle: Vehicle, s, kappa, cl, cd, head, closed: bool, v_start: float, heun: bool = True, cd_accel=None
):
    """Forward/backward solution for given wing coefficients at the nodes; returns (v, v_lim).

    cd_accel: the wing's drag coefficients while accelerating, if they differ from cd (a drag-reduction system
    that is open on the throttle only, as TUM's DRS); the braking pass uses cd.
    """
    vlim = vehicle.cornering_speed_limit(kappa, vehicle.wing_area * cl, head)
    k_l, cl_l, cd_l, h_l = (np.asarray(x, dtype=float).tolist() for x in (kappa, cl, cd, head))
    cdf_l = cd_l if cd_accel is None else np.asarray(cd_accel, dtype=float).tolist()
    limit = vehicle.accel_limit

    def brake_at(i: int, v: float) -> float:
        return limit(v, v + h_l[i], k_l[i], cl_l[i], cd_l[i], True)

    def accel_at(i: int, v: float) -> float:
        return limit(v, v + h_l[i], k_l[i], cl_l[i], cdf_l[i], False)

    return envelope(s, vlim, closed, v_start, brake_at, accel_at, heun), vlim


def envelope(s, vlim, closed: bool, v_start: float, brake_at, accel_at, heun: bool = True) -> np.ndarray:
    """The speed profile under the cornering limits vlim with the node-wise braking and acceleration limits.

    The braking envelope first; the forward pass then accelerates from the speeds actually driven and follows
    the envelope where it meets it, so every segment is one the car can drive (a plain min of the two passes
    would join a braked node to an accelerated one with more acceleration than either pass used).
    """
    ds = float(s[1] - s[0])
    n = len(s)
    vlim_l = np.asarray(vlim, dtype=float).tolist()
    if closed:  # nodes 0..n-2 are the loop, node n-1 repeats node 0
        m = n - 1
        start = int(np.argmin(vlim[:m]))
        fwd_order = [(start + k) % m for k in range(m + 1)]
        bwd_order = fwd_order[::-1]
        v_b = _pass(ds, brake_at, vlim_l[:m], bwd_order, vlim_l[start], s, heun)
        cap = np.minimum(vlim[:m], v_b).tolist()
        v_first = float(cap[start])
        for _ in range(FLYING_LAP_PASSES):
            v_f = _pass(ds, accel_at, cap, fwd_order, v_first, s, heun)
            # a flying lap ends at the speed it started with; a car that arrives slower cannot hold that speed
            if v_f[start] >= v_first * (1.0 - 1e-6):
                break
            v_first = float(v_f[start])
        else:
            raise CarStopped(
                f"the car cannot hold its speed over a lap: it comes back to s={s[start]:.1f} m at "
                f"{v_f[start]:.2f} m/s after starting at {v_first:.2f} m/s (not enough power for drag and rolling "
                "resistance); it would stop"
            )
        return np.append(v_f, v_f[0])
    order = list(range(n))
    v_free = _pass(ds, accel_at, vlim_l, order, v_start, s, heun)
    v_b = _pass(ds, brake_at, vlim_l, order[::-1], float(v_free[-1]), s, heun)
    return _pass(ds, accel_at, np.minimum(vlim, v_b).tolist(), order, v_start, s, heun)


def check_limits(vehicle: Vehicle, s, v, kappa, cl, cd, head, vlim) -> None:
    """Raise LimitViolation if the profile corners faster than the car's limit, or accelerates / brakes harder on
    any segment than the car can anywhere along it (more grip than the tyres have, or energy from nowhere)."""
    v_l, k_l, cl_l, cd_l, h_l = (np.asarray(x, dtype=float).tolist() for x in (v, kappa, cl, cd, head))
    over = np.asarray(v) > np.asarray(vlim) * (1.0 + LIMIT_TOLERANCE) + LIMIT_SLACK_MPS2
    if np.any(over):
        i = int(np.argmax(over))
        raise LimitViolation(
            f"the lap corners at {v_l[i]:.2f} m/s at s={s[i]:.1f} m, above the car's limit {vlim[i]:.2f} m/s"
        )
    limit = vehicle.accel_limit
    for i in range(len(v_l) - 1):
        a_seg = (v_l[i + 1] ** 2 - v_l[i] ** 2) / (2.0 * (s[i + 1] - s[i]))
        braking = a_seg < 0
        # along the segment the car passes through the curvatures and the speeds of both ends (Heun steps use
        # the end node's limit at the start's speed): the largest of those bounds what the step may use
        need = -a_seg if braking else a_seg
        combos = ((i, v_l[i]), (i + 1, v_l[i + 1]), (i + 1, v_l[i]), (i, v_l[i + 1]))
        cap = -math.inf
        for j, speed in combos:  # each end at its own speed first: most segments are within those already
            cap = max(cap, limit(speed, speed + h_l[j], k_l[j], cl_l[j], cd_l[j], braking))
            if need <= cap * (1.0 + LIMIT_TOLERANCE) + LIMIT_SLACK_MPS2 and cap > 0:
                break
        if need > cap * (1.0 + LIMIT_TOLERANCE) + LIMIT_SLACK_MPS2 if cap > 0 else need > cap + LIMIT_SLACK_MPS2:
            what = "braking" if braking else "acceleration (energy from nowhere: more than power and grip give)"
            raise LimitViolation(
                f"the lap needs {need:.2f} m/s^2 of {what} at s={s[i]:.1f}-{s[i + 1]:.1f} m, the car has {cap:.2f}"
            )


def lap_times(s, v):
    return np.concatenate([[0.0], np.cumsum(2.0 * np.diff(s) / (v[1:] + v[:-1]))])


def schedule_along(controller: WingController, s, t, v, head, period: float, start_position, preroll_s: float = 0.0):
    """Run the controller along a speed profile (sample-and-hold every `period`) and return the wing setting at the
    nodes; the actuator moves at constant rate between decisions, exactly as in the ODE. On a closed track the
    controller first drives the last `preroll_s` of the lap (unlogged), so the wing enters the lap where it would
    be on a flying lap."""
    log = ControlLog()
    alpha, camber = start_position
    for tk in np.arange(max(t[-1] - preroll_s, 0.0), t[-1], period) if preroll_s > 0 else ():
        obs = Observation(
            float(np.interp(tk, t, s)),
            float(np.interp(tk, t, v)),
            float(np.interp(tk, t, v) + np.interp(tk, t, head)),
            alpha,
            camber,
        )
        decision = controller.decide(obs, period)
        alpha, camber = decision.alpha_deg, decision.camber
    times = np.arange(0.0, t[-1] + period, period)
    pos_a, pos_c = [alpha], [camber]
    s_k = np.interp(times, t, s)
    v_k = np.interp(times, t, v)
    h_k = np.interp(times, t, head)
    for k in range(len(times) - 1):
        obs = Observation(float(s_k[k]), float(v_k[k]), float(v_k[k] + h_k[k]), alpha, camber)
        decision, seconds = timed_decision(controller, obs, period)
        log.record(float(times[k]), float(s_k[k]), decision, seconds)
        alpha, camber = decision.alpha_deg, decision.camber
        pos_a.append(alpha)
        pos_c.append(camber)
    return np.interp(t, times, pos_a), np.interp(t, times, pos_c), log


def solve_qss(
    track: Track,
    vehicle: Vehicle,
    controller: WingController,
    plant: AeroModel,
    wind: Wind,
    ds_m: float = 5.0,
    period_s: float = 0.04,
    start_speed: float = 20.0,
    schedule_iterations: int = SCHEDULE_ITERATIONS,
) -> QssLap:
    """QSS lap with the controller in the loop.

    First the lap at the controller's start setting, iterating speed <-> Reynolds number (a rough Euler profile,
    then second-order passes until the speeds settle); then, for an active controller, `schedule_iterations` times:
    run the controller along the current profile and re-solve with its schedule.
    """
    if getattr(controller, "qss_only", False):  # the oracle: its own passes (aerorom.simulation.oracle)
        from aerorom.simulation.oracle import solve_oracle

        return solve_oracle(track, vehicle, controller, plant, wind, ds_m, start_speed)
    if not track.closed and not start_speed > 0:
        raise ValueError(f"start speed must be > 0 on an open track, got {start_speed}")
    s, kappa = track.grid(ds_m)
    alpha = np.full_like(s, controller.start_position[0])
    camber = np.full_like(s, controller.start_position[1])
    cl0, _ = wing_coefficients_at(vehicle, plant, alpha, camber, np.full_like(s, 50.0))
    v = np.minimum(vehicle.cornering_speed_limit(kappa, vehicle.wing_area * cl0), 90.0)  # first guess
    t = lap_times(s, v)

    wing_re = [np.empty(0)]

    def solve(alpha, camber, v, t, heun=True):
        head = np.asarray(wind.headwind(s, t)) * np.ones_like(s)
        cl, cd = wing_coefficients_at(vehicle, plant, alpha, camber, v + head)
        v_new, vlim = speed_profile(vehicle, s, kappa, cl, cd, head, track.closed, start_speed, heun)
        wing_re[0] = vehicle.reynolds(np.maximum(v + head, 1.0))  # logged: the Re the coefficients were taken at
        return v_new, lap_times(s, v_new), head, cl, cd, vlim

    v, t, *_ = solve(alpha, camber, v, t, heun=False)
    for _ in range(RE_ITERATIONS):
        v_old = v
        v, t, head, cl, cd, vlim = solve(alpha, camber, v, t)
        if np.max(np.abs(v - v_old) / v) < RE_TOLERANCE:
            break
    log = ControlLog()
    position = controller.start_position
    preroll = PREROLL_S if track.closed else 0.0
    for _ in range(0 if controller.is_static else schedule_iterations):
        alpha, camber, log = schedule_along(controller, s, t, v, head, period_s, position, preroll)
        if track.closed:  # flying lap: the wing starts where it ended
            position, preroll = (float(alpha[-1]), float(camber[-1])), 0.0
        v, t, head, cl, cd, vlim = solve(alpha, camber, v, t)
    check_limits(vehicle, s, v, kappa, cl, cd, head, vlim)
    return QssLap(s, v, t, alpha, camber, head, cl, cd, vlim, kappa, track.closed, log, np.asarray(wing_re[0], float))
