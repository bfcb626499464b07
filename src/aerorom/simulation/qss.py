"""Quasi-steady-state lap solver (forward/backward passes, as OpenLAP and TUM's laptime-simulation do).

At every node the car is at a steady state: the cornering limit v_lim(s) comes from the friction ellipse with
downforce; a forward pass accelerates with what power and the ellipse leave, a backward pass brakes with the
ellipse (plus drag and rolling resistance). The speed is the minimum of the three. Closed circuits start both
passes at the slowest corner, so the lap is a flying lap (entry speed = exit speed).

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


class CarStopped(RuntimeError):
    """The car cannot keep moving (no power, too steep a loss): the message says where."""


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

    @property
    def lap_time(self) -> float:
        return float(self.t[-1])


def wing_coefficients_at(vehicle: Vehicle, plant: AeroModel, alpha, camber, airspeed):
    """Plant 3D wing coefficients at the Reynolds number of each airspeed (clipped into the table)."""
    cl2, cd2 = plant.coefficients(alpha, camber, vehicle.reynolds(np.maximum(airspeed, 1.0)))
    return vehicle.wing_coefficients(cl2, cd2)


def _pass(vehicle, ds, kappa, cl, cd, head, vlim, order, v_first, braking, where, heun=True):
    """One forward (or, with braking=True over the reversed order, backward) pass in v^2: Heun steps (second
    order), or explicit Euler steps for a rough first profile."""
    kappa, cl, cd, head, vlim = (np.asarray(x, dtype=float).tolist() for x in (kappa, cl, cd, head, vlim))
    v = list(vlim)
    v[order[0]] = min(v_first, vlim[order[0]])
    limit = vehicle.accel_limit
    two_ds = 2.0 * ds
    for i, j in zip(order[:-1], order[1:]):
        vi = v[i]
        a_i = limit(vi, vi + head[i], kappa[i], cl[i], cd[i], braking)
        u = vi * vi + two_ds * a_i
        if heun and u > 0.0:
            v_pred = min(math.sqrt(u), vlim[j])
            u = vi * vi + ds * (a_i + limit(v_pred, v_pred + head[j], kappa[j], cl[j], cd[j], braking))
        if u <= 0.0:
            raise CarStopped(
                f"the car stops at s={where[j]:.1f} m (not enough power to overcome drag and rolling resistance)"
            )
        vj = math.sqrt(u)
        if vj < v[j]:
            v[j] = vj
    return np.array(v)


def speed_profile(vehicle: Vehicle, s, kappa, cl, cd, head, closed: bool, v_start: float, heun: bool = True):
    """Forward/backward solution for given wing coefficients at the nodes; returns (v, v_lim)."""
    cla = vehicle.body_cla + vehicle.wing_area * cl
    vlim = vehicle.cornering_speed_limit(kappa, cla)
    ds = float(s[1] - s[0])
    n = len(s)
    if closed:  # nodes 0..n-2 are the loop, node n-1 repeats node 0
        m = n - 1
        start = int(np.argmin(vlim[:m]))
        fwd_order = [(start + k) % m for k in range(m + 1)]
        bwd_order = fwd_order[::-1]
        cut = slice(0, m)
        v_f = _pass(
            vehicle, ds, kappa[cut], cl[cut], cd[cut], head[cut], vlim[cut], fwd_order, vlim[start], False, s, heun
        )
        v_b = _pass(
            vehicle, ds, kappa[cut], cl[cut], cd[cut], head[cut], vlim[cut], bwd_order, vlim[start], True, s, heun
        )
        v = np.minimum(v_f, v_b)
        v = np.append(v, v[0])
    else:
        order = list(range(n))
        v_f = _pass(vehicle, ds, kappa, cl, cd, head, vlim, order, v_start, False, s, heun)
        v_b = _pass(
            vehicle, ds, kappa, cl, cd, head, vlim, order[::-1], float(v_f[-1]), True, s, heun
        )  # open end: no braking
        v = np.minimum(v_f, v_b)
    return v, vlim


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
    if not track.closed and not start_speed > 0:
        raise ValueError(f"start speed must be > 0 on an open track, got {start_speed}")
    s, kappa = track.grid(ds_m)
    alpha = np.full_like(s, controller.start_position[0])
    camber = np.full_like(s, controller.start_position[1])
    cl0, _ = wing_coefficients_at(vehicle, plant, alpha, camber, np.full_like(s, 50.0))
    v = np.minimum(
        vehicle.cornering_speed_limit(kappa, vehicle.body_cla + vehicle.wing_area * cl0), 90.0
    )  # first guess
    t = lap_times(s, v)

    def solve(alpha, camber, v, t, heun=True):
        head = np.asarray(wind.headwind(s, t)) * np.ones_like(s)
        cl, cd = wing_coefficients_at(vehicle, plant, alpha, camber, v + head)
        v_new, vlim = speed_profile(vehicle, s, kappa, cl, cd, head, track.closed, start_speed, heun)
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
    return QssLap(s, v, t, alpha, camber, head, cl, cd, vlim, kappa, track.closed, log)
