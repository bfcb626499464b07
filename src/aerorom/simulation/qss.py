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
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from aerorom.simulation.aero import AeroModel
from aerorom.simulation.control import Observation, WingController
from aerorom.simulation.track import Track
from aerorom.simulation.vehicle import (
    DRIVE_TABLE_STEP,
    MU_FLOOR_FRACTION,
    TYRE_LOAD_FLOOR_N,
    Vehicle,
    _aitken,
)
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


LimitAt = Callable[[int, float], float]  # (node index, speed [m/s]) -> acceleration or deceleration limit [m/s^2]
LimitsAt = Callable[[np.ndarray, np.ndarray], np.ndarray]  # the same on arrays of node indices and speeds

# Vehicle's methods the fused limits transcribe: a car that overrides any of them (a subclass, or a method set on
# the instance) is asked through its own accel_limit instead
_FUSED_METHODS = ("accel_limit", "_grip", "steerable_accel", "drive_force")


def _has_own_limits(vehicle: Vehicle) -> bool:
    own = vars(vehicle)
    return any(name in own or getattr(type(vehicle), name) is not getattr(Vehicle, name) for name in _FUSED_METHODS)


@dataclass(frozen=True)
class NodeLimits:
    """The car's limits at the solver's nodes (see node_limits): brake_at / accel_at on one node and speed,
    brake_all / accel_all on arrays of them (None where only the scalar forms exist)."""

    brake_at: LimitAt
    accel_at: LimitAt
    brake_all: LimitsAt | None = None
    accel_all: LimitsAt | None = None


def node_limits(vehicle: Vehicle, kappa, cl, cd, head, cd_accel=None) -> NodeLimits:
    """The car's largest deceleration (brake_at(i, v)) and acceleration (accel_at(i, v)) [m/s^2] at node i and
    speed v [m/s]: ``vehicle.accel_limit(v, v + head[i], kappa[i], cl[i], cd[i], braking)``, with cd_accel[i]
    accelerating if given. kappa in 1/m, head (headwind) in m/s, cl/cd the wing's 3D coefficients at the nodes.

    These are the passes' inner loop (~10^4 calls a lap): for a plain Vehicle they are that method's arithmetic
    written out once per lap, with what a node does not change per call (lift and drag areas, curvature) computed
    up front and every constant a local, so each call is one Python frame instead of three to six; brake_all and
    accel_all are the same on arrays. The operations and their order are the method's, so the results are the
    same floats (tests/simulation/test_lap.py compares them on every branch).
    """
    k_l, cl_l, cd_l, h_l = (np.asarray(x, dtype=float).tolist() for x in (kappa, cl, cd, head))
    cdf_l = cd_l if cd_accel is None else np.asarray(cd_accel, dtype=float).tolist()
    if _has_own_limits(vehicle):
        limit = vehicle.accel_limit

        def brake_method(i: int, v: float) -> float:
            return limit(v, v + h_l[i], k_l[i], cl_l[i], cd_l[i], True)

        def accel_method(i: int, v: float) -> float:
            return limit(v, v + h_l[i], k_l[i], cl_l[i], cdf_l[i], False)

        return NodeLimits(brake_method, accel_method)
    return NodeLimits(
        *_fused_limits(vehicle, k_l, cl_l, cd_l, cdf_l, h_l), *_fused_limit_arrays(vehicle, k_l, cl_l, cd_l, cdf_l, h_l)
    )


def _fused_limits(car: Vehicle, k_l, cl_l, cd_l, cdf_l, h_l) -> tuple[LimitAt, LimitAt]:
    """Vehicle.accel_limit (with _grip, steerable_accel, drive_force) on the nodes' lists; see node_limits."""
    sens, f0, mxf, myf, mxr, myr, weak = car._grip_constants
    m, k_long, k_lat_f, k_lat_r = car.mass, car.k_long, car.k_lat_front, car.k_lat_rear
    half_rho, area, cla_f, cla_rb = 0.5 * car.rho, car.wing_area, car.cla_front, car.cla_rear_body
    static_f, static_r, share_f, share_r = car.static_front, car.static_rear, car.share_front, car.share_rear
    rolling, weight, body_cda = car.cfg.rolling_resistance, car.mass * car.g, car.body_cda
    floor, lo = TYRE_LOAD_FLOOR_N, MU_FLOOR_FRACTION
    lo_mxf, lo_myf, lo_mxr, lo_myr = lo * mxf, lo * myf, lo * mxr, lo * myr
    rear_driven, drive, drive_last, step = car._rear_driven, car._drive, car._drive_last, DRIVE_TABLE_STEP
    sqrt = math.sqrt
    # per node, as accel_limit and _grip group them: rear lift area, total lift area, drag areas
    wing_cla = [area * c for c in cl_l]
    cla_rear = [cla_rb + w for w in wing_cla]
    cla_total = [cla_f + cla_rb + w for w in wing_cla]
    cda_brake = [body_cda + area * c for c in cd_l]
    cda_accel = cda_brake if cdf_l is cd_l else [body_cda + area * c for c in cdf_l]

    def front_usage(base_f: float, df: float, fy_abs: float) -> float:
        """_grip's lateral usage of the front axle (base_f: the front tyres' load before lateral transfer)."""
        fi, fo = base_f - df, base_f + df
        fi = fi if fi > floor else floor
        fo = fo if fo > floor else floor
        mu = myf - sens * (fi - f0)
        py_f = (mu if mu > lo_myf else lo_myf) * fi
        mu = myf - sens * (fo - f0)
        py_f += (mu if mu > lo_myf else lo_myf) * fo
        return fy_abs * share_f / py_f

    def traction(base_f: float, base_r: float, df: float, dr: float, fy_abs: float) -> float:
        """_grip's traction left after the lateral force (driven axles)."""
        ri, ro = base_r - dr, base_r + dr
        ri = ri if ri > floor else floor
        ro = ro if ro > floor else floor
        d_ri, d_ro = sens * (ri - f0), sens * (ro - f0)
        mu = myr - d_ri
        py_r = (mu if mu > lo_myr else lo_myr) * ri
        mu = myr - d_ro
        py_r += (mu if mu > lo_myr else lo_myr) * ro
        mu = mxr - d_ri
        px_r = (mu if mu > lo_mxr else lo_mxr) * ri
        mu = mxr - d_ro
        px_r += (mu if mu > lo_mxr else lo_mxr) * ro
        u_r = fy_abs * share_r / py_r
        out = px_r * (sqrt(1.0 - u_r * u_r) if u_r < 1.0 else 0.0)
        if rear_driven:
            return out
        fi, fo = base_f - df, base_f + df
        fi = fi if fi > floor else floor
        fo = fo if fo > floor else floor
        d_fi, d_fo = sens * (fi - f0), sens * (fo - f0)
        mu = myf - d_fi
        py_f = (mu if mu > lo_myf else lo_myf) * fi
        mu = myf - d_fo
        py_f += (mu if mu > lo_myf else lo_myf) * fo
        mu = mxf - d_fi
        px_f = (mu if mu > lo_mxf else lo_mxf) * fi
        mu = mxf - d_fo
        px_f += (mu if mu > lo_mxf else lo_mxf) * fo
        u_f = fy_abs * share_f / py_f
        return out + px_f * (sqrt(1.0 - u_f * u_f) if u_f < 1.0 else 0.0)

    def braking(base_f: float, base_r: float, df: float, dr: float, fy_abs: float) -> float:
        """_grip's braking grip left after the lateral force (both axles)."""
        fi, fo, ri, ro = base_f - df, base_f + df, base_r - dr, base_r + dr
        fi = fi if fi > floor else floor
        fo = fo if fo > floor else floor
        ri = ri if ri > floor else floor
        ro = ro if ro > floor else floor
        d_fi, d_fo, d_ri, d_ro = sens * (fi - f0), sens * (fo - f0), sens * (ri - f0), sens * (ro - f0)
        mu = myf - d_fi
        py_f = (mu if mu > lo_myf else lo_myf) * fi
        mu = myf - d_fo
        py_f += (mu if mu > lo_myf else lo_myf) * fo
        mu = myr - d_ri
        py_r = (mu if mu > lo_myr else lo_myr) * ri
        mu = myr - d_ro
        py_r += (mu if mu > lo_myr else lo_myr) * ro
        mu = mxf - d_fi
        px_fi = (mu if mu > lo_mxf else lo_mxf) * fi
        mu = mxf - d_fo
        px_f = 2.0 * px_fi if weak else px_fi + (mu if mu > lo_mxf else lo_mxf) * fo
        mu = mxr - d_ri
        px_r = (mu if mu > lo_mxr else lo_mxr) * ri
        mu = mxr - d_ro
        px_r += (mu if mu > lo_mxr else lo_mxr) * ro
        u_f = fy_abs * share_f / py_f
        u_r = fy_abs * share_r / py_r
        ell_f = sqrt(1.0 - u_f * u_f) if u_f < 1.0 else 0.0
        ell_r = sqrt(1.0 - u_r * u_r) if u_r < 1.0 else 0.0
        return px_f * ell_f + px_r * ell_r

    def brake_at(i: int, v: float) -> float:
        air = v + h_l[i]
        q = half_rho * air * abs(air)
        fy = m * v * v * k_l[i]
        fy_abs = fy if fy >= 0.0 else -fy
        ay = fy_abs / m
        hq = 0.5 * q
        base_f, base_r = static_f + hq * cla_f, static_r + hq * cla_rear[i]
        df, dr = k_lat_f * ay, k_lat_r * ay
        resist = q * cda_brake[i] + rolling * (weight + q * cla_total[i])
        a1 = (braking(base_f, base_r, df, dr, fy_abs) + resist) / m
        if k_long == 0.0:
            return a1
        a_x = -a1  # braking: the load moves forward
        a2 = (braking(base_f - k_long * a_x, base_r + k_long * a_x, df, dr, fy_abs) + resist) / m
        return _aitken(a1, a2)

    def accel_at(i: int, v: float) -> float:
        air = v + h_l[i]
        q = half_rho * air * abs(air)
        fy = m * v * v * k_l[i]
        fy_abs = fy if fy >= 0.0 else -fy
        ay = fy_abs / m
        hq = 0.5 * q
        base_f, base_r = static_f + hq * cla_f, static_r + hq * cla_rear[i]
        df, dr = k_lat_f * ay, k_lat_r * ay
        resist = q * cda_accel[i] + rolling * (weight + q * cla_total[i])
        x = v / step
        j = int(x)
        power = drive[-1] if j > drive_last else drive[j] + (x - j) * (drive[j + 1] - drive[j])
        g1 = traction(base_f, base_r, df, dr, fy_abs)
        a = ((power if power < g1 else g1) - resist) / m
        if not (k_long == 0.0 or power <= g1 or a <= 0.0):  # traction-limited: load transfer to the rear
            g2 = traction(base_f - k_long * a, base_r + k_long * a, df, dr, fy_abs)
            a = _aitken(a, ((power if power < g2 else g2) - resist) / m)
            a_power = (power - resist) / m
            a = a if a < a_power else a_power
        # steerable_accel: no more than leaves the unloaded front axle its share of the lateral force
        if a <= 0.0 or k_long == 0.0:
            return a
        u_acc = front_usage(base_f - k_long * a, df, fy_abs)
        if u_acc <= 1.0:
            return a
        u_0 = front_usage(base_f, df, fy_abs)
        if u_0 >= 1.0:
            return 0.0
        return a * (1.0 - u_0) / (u_acc - u_0) * (1.0 - 1e-3)

    return brake_at, accel_at


def _fused_limit_arrays(car: Vehicle, k_l, cl_l, cd_l, cdf_l, h_l) -> tuple[LimitsAt, LimitsAt]:
    """_fused_limits on arrays: (brake_all, accel_all), each (nodes, speeds) -> limits [m/s^2] at those nodes
    (an int array) and speeds [m/s] (finite). The same operations in the same order, with the branches as
    np.where, so every element is the float the scalar function gives."""
    sens, f0, mxf, myf, mxr, myr, weak = car._grip_constants
    m, k_long, k_lat_f, k_lat_r = car.mass, car.k_long, car.k_lat_front, car.k_lat_rear
    half_rho, area, cla_f, cla_rb = 0.5 * car.rho, car.wing_area, car.cla_front, car.cla_rear_body
    static_f, static_r, share_f, share_r = car.static_front, car.static_rear, car.share_front, car.share_rear
    rolling, weight, body_cda = car.cfg.rolling_resistance, car.mass * car.g, car.body_cda
    floor, lo = TYRE_LOAD_FLOOR_N, MU_FLOOR_FRACTION
    lo_mxf, lo_myf, lo_mxr, lo_myr = lo * mxf, lo * myf, lo * mxr, lo * myr
    rear_driven, drive_last, step = car._rear_driven, car._drive_last, DRIVE_TABLE_STEP
    drive = np.asarray(car._drive, dtype=float)
    kappa, head = np.asarray(k_l, dtype=float), np.asarray(h_l, dtype=float)
    wing_cla = area * np.asarray(cl_l, dtype=float)
    cla_rear = cla_rb + wing_cla
    cla_total = (cla_f + cla_rb) + wing_cla
    cda_brake = body_cda + area * np.asarray(cd_l, dtype=float)
    cda_accel = cda_brake if cdf_l is cd_l else body_cda + area * np.asarray(cdf_l, dtype=float)
    where = np.where

    def mu_load(mu_ref: float, mu_lo: float, load):
        """Tyre friction at this load times the load (load-sensitive mu, floored), as _grip writes it out."""
        mu = mu_ref - sens * (load - f0)
        return where(mu > mu_lo, mu, mu_lo) * load

    def ellipse(usage):
        return where(usage < 1.0, np.sqrt(np.maximum(1.0 - usage * usage, 0.0)), 0.0)

    def front_usage(base_f, df, fy_abs):
        fi, fo = np.maximum(base_f - df, floor), np.maximum(base_f + df, floor)
        return fy_abs * share_f / (mu_load(myf, lo_myf, fi) + mu_load(myf, lo_myf, fo))

    def traction(base_f, base_r, df, dr, fy_abs):
        ri, ro = np.maximum(base_r - dr, floor), np.maximum(base_r + dr, floor)
        py_r = mu_load(myr, lo_myr, ri) + mu_load(myr, lo_myr, ro)
        px_r = mu_load(mxr, lo_mxr, ri) + mu_load(mxr, lo_mxr, ro)
        out = px_r * ellipse(fy_abs * share_r / py_r)
        if rear_driven:
            return out
        fi, fo = np.maximum(base_f - df, floor), np.maximum(base_f + df, floor)
        py_f = mu_load(myf, lo_myf, fi) + mu_load(myf, lo_myf, fo)
        px_f = mu_load(mxf, lo_mxf, fi) + mu_load(mxf, lo_mxf, fo)
        return out + px_f * ellipse(fy_abs * share_f / py_f)

    def braking(base_f, base_r, df, dr, fy_abs):
        fi, fo = np.maximum(base_f - df, floor), np.maximum(base_f + df, floor)
        ri, ro = np.maximum(base_r - dr, floor), np.maximum(base_r + dr, floor)
        py_f = mu_load(myf, lo_myf, fi) + mu_load(myf, lo_myf, fo)
        py_r = mu_load(myr, lo_myr, ri) + mu_load(myr, lo_myr, ro)
        px_fi = mu_load(mxf, lo_mxf, fi)
        px_f = 2.0 * px_fi if weak else px_fi + mu_load(mxf, lo_mxf, fo)
        px_r = mu_load(mxr, lo_mxr, ri) + mu_load(mxr, lo_mxr, ro)
        return px_f * ellipse(fy_abs * share_f / py_f) + px_r * ellipse(fy_abs * share_r / py_r)

    def aitken(a1, a2):
        """vehicle._aitken elementwise."""
        denom = a2 - 2.0 * a1
        ratio = where(a1 != 0.0, (a2 - a1) / where(a1 != 0.0, a1, 1.0), 1.0)
        extrapolated = a2 - (a2 - a1) ** 2 / where(denom != 0.0, denom, 1.0)
        return where((denom != 0.0) & (-0.5 < ratio) & (ratio < 0.5), extrapolated, a2)

    def state(nodes, v, cda):
        """What both limits share: (q, lateral force, per-axle loads before transfer and their transfer, drag)."""
        air = v + head[nodes]
        q = half_rho * air * np.abs(air)
        fy_abs = np.abs(m * v * v * kappa[nodes])
        ay = fy_abs / m
        hq = 0.5 * q
        resist = q * cda[nodes] + rolling * (weight + q * cla_total[nodes])
        return fy_abs, static_f + hq * cla_f, static_r + hq * cla_rear[nodes], k_lat_f * ay, k_lat_r * ay, resist

    def brake_all(nodes, v):
        fy_abs, base_f, base_r, df, dr, resist = state(nodes, v, cda_brake)
        a1 = (braking(base_f, base_r, df, dr, fy_abs) + resist) / m
        if k_long == 0.0:
            return a1
        a_x = -a1
        a2 = (braking(base_f - k_long * a_x, base_r + k_long * a_x, df, dr, fy_abs) + resist) / m
        return aitken(a1, a2)

    def accel_all(nodes, v):
        fy_abs, base_f, base_r, df, dr, resist = state(nodes, v, cda_accel)
        x = v / step
        j = x.astype(int)  # int() of a positive float: its floor
        jj = np.minimum(j, drive_last)
        power = where(j > drive_last, drive[-1], drive[jj] + (x - jj) * (drive[jj + 1] - drive[jj]))
        g1 = traction(base_f, base_r, df, dr, fy_abs)
        a1 = (where(power < g1, power, g1) - resist) / m
        if k_long == 0.0:
            return a1
        g2 = traction(base_f - k_long * a1, base_r + k_long * a1, df, dr, fy_abs)
        a = aitken(a1, (where(power < g2, power, g2) - resist) / m)
        a_power = (power - resist) / m
        a = where((power <= g1) | (a1 <= 0.0), a1, where(a < a_power, a, a_power))
        u_acc = front_usage(base_f - k_long * a, df, fy_abs)
        u_0 = front_usage(base_f, df, fy_abs)
        scaled = a * (1.0 - u_0) / where(u_acc != u_0, u_acc - u_0, 1.0) * (1.0 - 1e-3)
        return where((a <= 0.0) | (u_acc <= 1.0), a, where(u_0 >= 1.0, 0.0, scaled))

    return brake_all, accel_all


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


def _pass(ds, limit_at, vlim, order, v_first, where, heun=True, limit_all: LimitsAt | None = None):
    """One forward (or, with a braking limit over the reversed order, backward) pass in v^2: Heun steps (second
    order), or explicit Euler steps for a rough first profile. limit_at(i, v) is the acceleration (or deceleration)
    [m/s^2] the car has at node i and speed v [m/s]; limit_all, if given, the same on arrays (then the steps from
    nodes at their limit vlim are taken all at once, see _steps_from_limit)."""
    v = list(vlim)
    v[order[0]] = min(v_first, vlim[order[0]])
    two_ds = 2.0 * ds
    from_limit = [None] * (len(order) - 1) if limit_all is None else _steps_from_limit(ds, limit_all, vlim, order, heun)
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
    vehicle: Vehicle, s, kappa, cl, cd, head, closed: bool, v_start: float, heun: bool = True, cd_accel=None
):
    """Forward/backward solution for given wing coefficients at the nodes; returns (v, v_lim).

    cd_accel: the wing's drag coefficients while accelerating, if they differ from cd (a drag-reduction system
    that is open on the throttle only, as TUM's DRS); the braking pass uses cd.
    """
    vlim = vehicle.cornering_speed_limit(kappa, vehicle.wing_area * cl, head)
    lim = node_limits(vehicle, kappa, cl, cd, head, cd_accel)
    return envelope(s, vlim, closed, v_start, lim.brake_at, lim.accel_at, heun, lim.brake_all, lim.accel_all), vlim


def envelope(
    s,
    vlim,
    closed: bool,
    v_start: float,
    brake_at: LimitAt,
    accel_at: LimitAt,
    heun: bool = True,
    brake_all: LimitsAt | None = None,
    accel_all: LimitsAt | None = None,
) -> np.ndarray:
    """The speed profile [m/s] under the cornering limits vlim [m/s] with the node-wise braking and acceleration
    limits (brake_at, accel_at; brake_all, accel_all: the same on arrays, optional, see _pass).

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
        v_b = _pass(ds, brake_at, vlim_l[:m], bwd_order, vlim_l[start], s, heun, brake_all)
        cap = np.minimum(vlim[:m], v_b).tolist()
        v_first = float(cap[start])
        for _ in range(FLYING_LAP_PASSES):
            v_f = _pass(ds, accel_at, cap, fwd_order, v_first, s, heun, accel_all)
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
    v_free = _pass(ds, accel_at, vlim_l, order, v_start, s, heun, accel_all)
    v_b = _pass(ds, brake_at, vlim_l, order[::-1], float(v_free[-1]), s, heun, brake_all)
    return _pass(ds, accel_at, np.minimum(vlim, v_b).tolist(), order, v_start, s, heun, accel_all)


def check_limits(vehicle: Vehicle, s, v, kappa, cl, cd, head, vlim) -> None:
    """Raise LimitViolation if the profile corners faster than the car's limit, or accelerates / brakes harder on
    any segment than the car can anywhere along it (more grip than the tyres have, or energy from nowhere)."""
    v_l = np.asarray(v, dtype=float).tolist()
    over = np.asarray(v) > np.asarray(vlim) * (1.0 + LIMIT_TOLERANCE) + LIMIT_SLACK_MPS2
    if np.any(over):
        i = int(np.argmax(over))
        raise LimitViolation(
            f"the lap corners at {v_l[i]:.2f} m/s at s={s[i]:.1f} m, above the car's limit {vlim[i]:.2f} m/s"
        )
    lim = node_limits(vehicle, kappa, cl, cd, head)
    if lim.brake_all is not None and lim.accel_all is not None:
        failed = _first_over_limit(lim.brake_all, lim.accel_all, np.asarray(s, dtype=float), np.asarray(v_l))
    else:
        failed = _first_over_limit_by_node(lim, s, v_l)
    if failed is not None:
        i, need, cap, braking = failed
        what = "braking" if braking else "acceleration (energy from nowhere: more than power and grip give)"
        raise LimitViolation(
            f"the lap needs {need:.2f} m/s^2 of {what} at s={s[i]:.1f}-{s[i + 1]:.1f} m, the car has {cap:.2f}"
        )


def _within(need: float, cap: float) -> bool:
    """A segment's need [m/s^2] is within the largest limit cap [m/s^2] along it (with check_limits' slack)."""
    return need <= cap * (1.0 + LIMIT_TOLERANCE) + LIMIT_SLACK_MPS2 if cap > 0 else need <= cap + LIMIT_SLACK_MPS2


def _first_over_limit_by_node(lim: NodeLimits, s, v_l: list) -> tuple[int, float, float, bool] | None:
    """check_limits' segment test one segment at a time: (segment, need, cap, braking) of the first that fails."""
    for i in range(len(v_l) - 1):
        a_seg = (v_l[i + 1] ** 2 - v_l[i] ** 2) / (2.0 * (s[i + 1] - s[i]))
        braking = a_seg < 0
        # along the segment the car passes through the curvatures and the speeds of both ends (Heun steps use
        # the end node's limit at the start's speed): the largest of those bounds what the step may use
        need = -a_seg if braking else a_seg
        combos = ((i, v_l[i]), (i + 1, v_l[i + 1]), (i + 1, v_l[i]), (i, v_l[i + 1]))
        cap = -math.inf
        limit_at = lim.brake_at if braking else lim.accel_at
        for j, speed in combos:  # each end at its own speed first: most segments are within those already
            cap = max(cap, limit_at(j, speed))
            if need <= cap * (1.0 + LIMIT_TOLERANCE) + LIMIT_SLACK_MPS2 and cap > 0:
                break
        if not _within(need, cap):
            return i, need, cap, braking
    return None


def _first_over_limit(
    brake_all: LimitsAt, accel_all: LimitsAt, s: np.ndarray, v: np.ndarray
) -> tuple[int, float, float, bool] | None:
    """_first_over_limit_by_node on all segments at once. It takes the largest limit of all four (node, speed)
    combinations where the other stops at the first that covers the need: the same verdict (a larger cap only
    passes what a smaller one passed), and a failing segment reports the same cap (it never stopped early)."""
    a_seg = (v[1:] ** 2 - v[:-1] ** 2) / (2.0 * (s[1:] - s[:-1]))
    braking = a_seg < 0
    need = np.where(braking, -a_seg, a_seg)
    seg = np.arange(len(a_seg))
    cap = np.full(len(a_seg), -math.inf)
    for mask, limit_all in ((braking, brake_all), (~braking, accel_all)):
        rows = seg[mask]
        for nodes, speeds in ((rows, v[rows]), (rows + 1, v[rows + 1]), (rows + 1, v[rows]), (rows, v[rows + 1])):
            cap[rows] = np.maximum(cap[rows], limit_all(nodes, speeds))
    bound = np.where(cap > 0, cap * (1.0 + LIMIT_TOLERANCE) + LIMIT_SLACK_MPS2, cap + LIMIT_SLACK_MPS2)
    failed = np.flatnonzero(need > bound)
    if failed.size == 0:
        return None
    i = int(failed[0])
    return i, float(need[i]), float(cap[i]), bool(braking[i])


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


def first_guess(track: Track, vehicle: Vehicle, plant: AeroModel, setting, ds_m: float, start_speed: float):
    """The solver's nodes and its first speed profile, shared by solve_qss and the oracle: (s [m], every ds_m [m]
    along the track; kappa [1/m] there; v [m/s], the cornering limit with the wing at `setting` = (alpha [deg],
    camber) at 50 m/s, capped at 90 m/s; t [s] along that profile). Raises ValueError for an open track without a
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
    if getattr(controller, "qss_only", False):  # the oracle: its own passes (aerorom.simulation.oracle)
        from aerorom.simulation.oracle import solve_oracle

        return solve_oracle(track, vehicle, controller, plant, wind, ds_m, start_speed)
    s, kappa, v, t = first_guess(track, vehicle, plant, controller.start_position, ds_m, start_speed)
    alpha = np.full_like(s, controller.start_position[0])
    camber = np.full_like(s, controller.start_position[1])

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
