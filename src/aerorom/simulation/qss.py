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
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from aerorom.simulation.aero import AeroModel
from aerorom.simulation.control import Observation, WingController
from aerorom.simulation.record import CarStopped, ControlLog, LimitViolation, QssLap, timed_decision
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


def wing_coefficients_at(vehicle: Vehicle, plant: AeroModel, alpha, shape, airspeed):
    """Plant 3D wing coefficients at alpha [deg], the shape setting (camber, or flap [deg]) and the Reynolds number
    of each airspeed [m/s] (clipped into the table)."""
    cl2, cd2 = plant.coefficients(alpha, shape, vehicle.reynolds(np.maximum(airspeed, 1.0)))
    return vehicle.wing_coefficients(cl2, cd2)


def front_coefficients_at(vehicle: Vehicle, plant: AeroModel, flap, airspeed):
    """Plant 3D coefficients of the front wing (its main plane at ``front_alpha_deg``) at its flap [deg] and the
    front wing's Reynolds number of each airspeed [m/s]."""
    flap = np.asarray(flap, dtype=float)
    alpha = np.full(flap.shape, vehicle.cfg.front_alpha_deg)
    cl2, cd2 = plant.coefficients(alpha, flap, vehicle.front_reynolds(np.maximum(airspeed, 1.0)))
    return vehicle.front_wing_coefficients(cl2, cd2)


LimitAt = Callable[[int, float], float]  # (node index, speed [m/s]) -> acceleration or deceleration limit [m/s^2]
LimitsAt = Callable[[np.ndarray, np.ndarray], np.ndarray]  # the same on arrays of node indices and speeds


@dataclass(frozen=True)
class NodeLimits:
    """The car's limits at the solver's nodes (see node_limits): brake_at / accel_at on one node and speed,
    brake_all / accel_all on arrays of them (the oracle's candidates offer the same four)."""

    brake_at: LimitAt
    accel_at: LimitAt
    brake_all: LimitsAt
    accel_all: LimitsAt


def node_limits(vehicle: Vehicle, kappa, cl, cd, head, cd_accel=None, front=None) -> NodeLimits:
    """The car's largest deceleration (brake_at(i, v)) and acceleration (accel_at(i, v), with cd_accel if given)
    [m/s^2] at node i and speed v [m/s], and the same on arrays (brake_all / accel_all): ``vehicle.accel_limit(s)``
    with the node's kappa [1/m], headwind [m/s] and wing coefficients bound (front: a front wing's (cl, cd) at the
    nodes; as lists for the scalar forms: the passes' inner loop reads floats faster from lists)."""
    kappa_a, cl_a, cd_a, head_a = (np.asarray(x, dtype=float) for x in (kappa, cl, cd, head))
    cdf_a = cd_a if cd_accel is None else np.asarray(cd_accel, dtype=float)
    zero = np.zeros_like(cl_a)
    clw_a, cdw_a = (zero, zero) if front is None else (np.asarray(x, dtype=float) * np.ones_like(cl_a) for x in front)
    k_l, cl_l, cd_l, h_l, cdf_l = (x.tolist() for x in (kappa_a, cl_a, cd_a, head_a, cdf_a))
    clw_l, cdw_l = clw_a.tolist(), cdw_a.tolist()
    limit, limits = vehicle.accel_limit, vehicle.accel_limits

    def brake_at(i: int, v: float) -> float:
        return limit(v, v + h_l[i], k_l[i], cl_l[i], cd_l[i], True, clw_l[i], cdw_l[i])

    def accel_at(i: int, v: float) -> float:
        return limit(v, v + h_l[i], k_l[i], cl_l[i], cdf_l[i], False, clw_l[i], cdw_l[i])

    def brake_all(nodes: np.ndarray, v: np.ndarray) -> np.ndarray:
        return limits(v, v + head_a[nodes], kappa_a[nodes], cl_a[nodes], cd_a[nodes], True, clw_a[nodes], cdw_a[nodes])

    def accel_all(nodes: np.ndarray, v: np.ndarray) -> np.ndarray:
        return limits(
            v, v + head_a[nodes], kappa_a[nodes], cl_a[nodes], cdf_a[nodes], False, clw_a[nodes], cdw_a[nodes]
        )

    return NodeLimits(brake_at, accel_at, brake_all, accel_all)


def _steps_from_limit(ds: float, limit_all: LimitsAt, vlim: list, order: list, heun: bool) -> list:
    """_pass's step of every segment (order[k] -> order[k+1]) from its start node's own limit vlim[order[k]],
    as u = v^2 [m^2/s^2] at the segment's end (None where that limit is not finite), all segments at once.

    Wherever the pass's speed is at the limit (a corner, or the braking envelope in the forward pass) its step is
    exactly this one, so the sequential pass only computes the steps of nodes below their limit."""
    out: list = [None] * (len(order) - 1)
    nodes = np.asarray(order)
    v_lim = np.asarray(vlim, dtype=float)
    from_limit = np.flatnonzero(np.isfinite(v_lim[nodes[:-1]]))
    if from_limit.size == 0:
        return out
    i, j = nodes[from_limit], nodes[from_limit + 1]
    vi = v_lim[i]
    a_i = limit_all(i, vi)
    u = vi * vi + 2.0 * ds * a_i
    if heun:
        go = np.flatnonzero(u > 0.0)
        root, cap = np.sqrt(u[go]), v_lim[j[go]]
        v_pred = np.where(cap < root, cap, root)  # min(root, cap)
        u[go] = vi[go] * vi[go] + ds * (a_i[go] + limit_all(j[go], v_pred))
    for k, value in zip(from_limit.tolist(), u.tolist()):
        out[k] = value
    return out


def _pass(ds, limit_at: LimitAt, limit_all: LimitsAt, vlim, order, v_first, where, heun=True):
    """One forward (or, with a braking limit over the reversed order, backward) pass in v^2: Heun steps (second
    order), or explicit Euler steps for a rough first profile. limit_at(i, v) is the acceleration (or deceleration)
    [m/s^2] the car has at node i and speed v [m/s]; limit_all the same on arrays (the steps from nodes at their
    limit vlim are taken all at once, see _steps_from_limit)."""
    v = list(vlim)
    v[order[0]] = min(v_first, vlim[order[0]])
    two_ds = 2.0 * ds
    from_limit = _steps_from_limit(ds, limit_all, vlim, order, heun)
    for i, j, u_limit in zip(order[:-1], order[1:], from_limit):
        vi = v[i]
        u = u_limit if vi == vlim[i] else None
        if u is None:  # below the limit (or no step from it): this node's own step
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
    vehicle: Vehicle,
    s,
    kappa,
    cl,
    cd,
    head,
    closed: bool,
    v_start: float,
    heun: bool = True,
    cd_accel=None,
    front=None,
):
    """Forward/backward solution for given wing coefficients at the nodes; returns (v, v_lim).

    cd_accel: the wing's drag coefficients while accelerating, if they differ from cd (a drag-reduction system
    that is open on the throttle only, as TUM's DRS); the braking pass uses cd. front: a front wing's (cl, cd).
    """
    front_cla = None if front is None else vehicle.front_wing_area * np.asarray(front[0], dtype=float)
    vlim = vehicle.cornering_speed_limit(kappa, vehicle.wing_area * cl, head, front_cla)
    lim = node_limits(vehicle, kappa, cl, cd, head, cd_accel, front)
    return envelope(s, vlim, closed, v_start, lim, heun), vlim


def envelope(s, vlim, closed: bool, v_start: float, lim: NodeLimits, heun: bool = True) -> np.ndarray:
    """The speed profile [m/s] under the cornering limits vlim [m/s] with the node-wise braking and acceleration
    limits lim (see _pass).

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
        v_b = _pass(ds, lim.brake_at, lim.brake_all, vlim_l[:m], bwd_order, vlim_l[start], s, heun)
        cap = np.minimum(vlim[:m], v_b).tolist()
        v_first = float(cap[start])
        for _ in range(FLYING_LAP_PASSES):
            v_f = _pass(ds, lim.accel_at, lim.accel_all, cap, fwd_order, v_first, s, heun)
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
    v_free = _pass(ds, lim.accel_at, lim.accel_all, vlim_l, order, v_start, s, heun)
    v_b = _pass(ds, lim.brake_at, lim.brake_all, vlim_l, order[::-1], float(v_free[-1]), s, heun)
    return _pass(ds, lim.accel_at, lim.accel_all, np.minimum(vlim, v_b).tolist(), order, v_start, s, heun)


def check_limits(vehicle: Vehicle, s, v, kappa, cl, cd, head, vlim, front=None) -> None:
    """Raise LimitViolation if the profile corners faster than the car's limit, or accelerates / brakes harder on
    any segment than the car can anywhere along it (more grip than the tyres have, or energy from nowhere).

    All segments at once: along a segment the car passes through the curvatures and the speeds of both ends (Heun
    steps use the end node's limit at the start's speed), so the largest limit of those four (node, speed)
    combinations bounds what the step may use."""
    v_l = np.asarray(v, dtype=float).tolist()
    over = np.asarray(v) > np.asarray(vlim) * (1.0 + LIMIT_TOLERANCE) + LIMIT_SLACK_MPS2
    if np.any(over):
        i = int(np.argmax(over))
        raise LimitViolation(
            f"the lap corners at {v_l[i]:.2f} m/s at s={s[i]:.1f} m, above the car's limit {vlim[i]:.2f} m/s"
        )
    lim = node_limits(vehicle, kappa, cl, cd, head, front=front)
    s, v = np.asarray(s, dtype=float), np.asarray(v_l)
    a_seg = (v[1:] ** 2 - v[:-1] ** 2) / (2.0 * (s[1:] - s[:-1]))
    braking = a_seg < 0
    need = np.where(braking, -a_seg, a_seg)
    seg = np.arange(len(a_seg))
    cap = np.full(len(a_seg), -math.inf)
    for mask, limit_all in ((braking, lim.brake_all), (~braking, lim.accel_all)):
        rows = seg[mask]
        for nodes, speeds in ((rows, v[rows]), (rows + 1, v[rows + 1]), (rows + 1, v[rows]), (rows, v[rows + 1])):
            cap[rows] = np.maximum(cap[rows], limit_all(nodes, speeds))
    bound = np.where(cap > 0, cap * (1.0 + LIMIT_TOLERANCE) + LIMIT_SLACK_MPS2, cap + LIMIT_SLACK_MPS2)
    failed = np.flatnonzero(need > bound)
    if failed.size:
        i = int(failed[0])
        what = "braking" if braking[i] else "acceleration (energy from nowhere: more than power and grip give)"
        raise LimitViolation(
            f"the lap needs {need[i]:.2f} m/s^2 of {what} at s={s[i]:.1f}-{s[i + 1]:.1f} m, the car has {cap[i]:.2f}"
        )


def lap_times(s, v):
    return np.concatenate([[0.0], np.cumsum(2.0 * np.diff(s) / (v[1:] + v[:-1]))])


def schedule_along(
    controller: WingController, s, t, v, head, period: float, start_position, preroll_s: float = 0.0, front=None
):
    """Run the controller along a speed profile (sample-and-hold every `period`) and return the wing setting at the
    nodes (alpha, shape, the front flap or None) and the log; the actuators move at constant rate between
    decisions, exactly as in the ODE. On a closed track the controller first drives the last `preroll_s` of the lap
    (unlogged), so the wing enters the lap where it would be on a flying lap. front: a front wing's flap [deg] at
    the start."""
    log = ControlLog()
    alpha, shape = start_position
    for tk in np.arange(max(t[-1] - preroll_s, 0.0), t[-1], period) if preroll_s > 0 else ():
        air = np.interp(tk, t, v) + np.interp(tk, t, head)
        obs = Observation(float(np.interp(tk, t, s)), float(np.interp(tk, t, v)), float(air), alpha, shape, front)
        decision = controller.decide(obs, period)
        alpha, shape, front = decision.alpha_deg, decision.shape, decision.front_flap_deg
    times = np.arange(0.0, t[-1] + period, period)
    pos_a, pos_c, pos_f = [alpha], [shape], [front]
    s_k = np.interp(times, t, s)
    v_k = np.interp(times, t, v)
    h_k = np.interp(times, t, head)
    for k in range(len(times) - 1):
        obs = Observation(float(s_k[k]), float(v_k[k]), float(v_k[k] + h_k[k]), alpha, shape, front)
        decision, seconds = timed_decision(controller, obs, period)
        log.record(float(times[k]), float(s_k[k]), decision, seconds)
        alpha, shape, front = decision.alpha_deg, decision.shape, decision.front_flap_deg
        pos_a.append(alpha)
        pos_c.append(shape)
        pos_f.append(front)
    fronts = None if front is None else np.interp(t, times, np.asarray(pos_f, dtype=float))
    return np.interp(t, times, pos_a), np.interp(t, times, pos_c), fronts, log


def first_guess(track: Track, vehicle: Vehicle, plant: AeroModel, setting, ds_m: float, start_speed: float):
    """The solver's nodes and its first speed profile, shared by solve_qss and the oracle: (s [m], every ds_m [m]
    along the track; kappa [1/m] there; v [m/s], the cornering limit with the wing at `setting` = (alpha [deg],
    shape) at 50 m/s, capped at 90 m/s; t [s] along that profile). Raises ValueError for an open track without a
    positive start speed [m/s]."""
    if not track.closed and not start_speed > 0:
        raise ValueError(f"start speed must be > 0 on an open track, got {start_speed}")
    s, kappa = track.grid(ds_m)
    # one setting at one airspeed: a single aero query serves every node
    cl0, _ = wing_coefficients_at(vehicle, plant, np.array([setting[0]]), np.array([setting[1]]), np.array([50.0]))
    v = np.minimum(vehicle.cornering_speed_limit(kappa, vehicle.wing_area * np.full_like(s, cl0[0])), 90.0)
    return s, kappa, v, lap_times(s, v)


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
    s, kappa, v, t = first_guess(track, vehicle, plant, controller.start_position, ds_m, start_speed)
    alpha = np.full_like(s, controller.start_position[0])
    shape = np.full_like(s, controller.start_position[1])
    start_front = controller.start_front
    front = None if start_front is None else np.full_like(s, start_front)

    def solve(alpha, shape, front, v, t, heun=True):
        head = np.asarray(wind.headwind(s, t)) * np.ones_like(s)
        cl, cd = wing_coefficients_at(vehicle, plant, alpha, shape, v + head)
        coef_f = None if front is None else front_coefficients_at(vehicle, plant, front, v + head)
        v_new, vlim = speed_profile(vehicle, s, kappa, cl, cd, head, track.closed, start_speed, heun, front=coef_f)
        re = vehicle.reynolds(np.maximum(v + head, 1.0))  # logged: the Re the coefficients were taken at
        return v_new, lap_times(s, v_new), head, cl, cd, vlim, re, coef_f

    v, t, *_ = solve(alpha, shape, front, v, t, heun=False)
    for _ in range(RE_ITERATIONS):
        v_old = v
        v, t, head, cl, cd, vlim, re, coef_f = solve(alpha, shape, front, v, t)
        if np.max(np.abs(v - v_old) / v) < RE_TOLERANCE:
            break
    log = ControlLog()
    position = controller.start_position
    preroll = PREROLL_S if track.closed else 0.0
    for k in range(0 if controller.is_static else schedule_iterations):
        controller.plan(s, v, kappa, track.closed, k == 0)  # first on the fixed setting's profile (two_mode: zones)
        alpha, shape, front, log = schedule_along(
            controller, s, t, v, head, period_s, position, preroll, None if front is None else start_front
        )
        if track.closed:  # flying lap: the wing starts where it ended
            position, preroll = (float(alpha[-1]), float(shape[-1])), 0.0
            start_front = None if front is None else float(front[-1])
        v, t, head, cl, cd, vlim, re, coef_f = solve(alpha, shape, front, v, t)
    check_limits(vehicle, s, v, kappa, cl, cd, head, vlim, coef_f)
    lap = QssLap(s, v, t, alpha, shape, head, cl, cd, vlim, kappa, track.closed, log, np.asarray(re, float))
    if front is not None:
        assert coef_f is not None
        lap.front_flap_deg, (lap.cl_front, lap.cd_front) = front, coef_f
    return lap
