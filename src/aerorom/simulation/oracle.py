"""The oracle lap solver (``controller=oracle``, QSS only): the best a rear wing could do on a lap, as the yardstick
for the real controllers.

At every node the wing takes, among settings gridded over the actuator's position limits (rate limits ignored,
the plant's own coefficients at the node's Reynolds number), the one that maximises what the phase needs: the
cornering limit, the forward acceleration (forward pass) or the deceleration (braking pass). The QSS passes are
monotone in the node-wise limits, so maximising each limit maximises the speed everywhere: no controller with the
same actuator limits can be faster (up to the grid's resolution). Candidates that no phase needs are dropped first:
braking wants lift and drag (both slow the car), acceleration lift and little drag (the lower convex hull of the
(CL, CD) points), cornering lift (ties: the least drag).

A car with a front wing (the 2026 car) has both main planes fixed: the candidates are a grid of (rear flap, front
flap) settings whose aero balance stays within ``balance_band_pct`` of Corner Mode's at every node, and since lift
on either axle counts, they are pruned by dominance in (front lift, rear lift, drag) instead of the hull.
"""

from __future__ import annotations

import math

import numpy as np

from aerorom.simulation.aero import AeroModel, shape_input
from aerorom.simulation.control import Actuator, ControllerConfig, actuator
from aerorom.simulation.qss import (
    RE_TOLERANCE,
    NodeLimits,
    check_limits,
    envelope,
    first_guess,
    front_coefficients_at,
    lap_times,
    node_limits,
    wing_coefficients_at,
)
from aerorom.simulation.record import ControlLog, QssLap
from aerorom.simulation.track import Track
from aerorom.simulation.vehicle import Vehicle
from aerorom.simulation.wind import Wind

ORACLE_ITERATIONS = 4  # speed <-> Reynolds number (the candidates' coefficients depend on the speed)
ORACLE_GRID = (5, 3)  # alpha x shape (camber, or flap) settings over the actuators' position limits
ORACLE_FLAP_GRID = 5  # a two-wing car: settings of each flap over its position limits (5 x 5, band permitting)
EDGE_SPEEDS_MPS = (45.0, 65.0, 85.0)  # ... plus the band's edges at these speeds (see flap_settings)


def candidate_settings(cfg: ControllerConfig, act: Actuator) -> list[tuple[float, float]]:
    """(alpha [deg], shape) settings: ORACLE_GRID over the actuators' position limits (alpha cfg's, the shape act's:
    every 5 deg and every 0.02 camber for the default NACA limits) plus the fixed and DRS settings. Measured on the
    NACA wing: a 9 x 5 grid changes the lap by < 5 ms and costs twice the time."""
    alphas = np.linspace(cfg.alpha_min_deg, cfg.alpha_max_deg, ORACLE_GRID[0])
    shapes = np.linspace(act.low, act.high, ORACLE_GRID[1])
    grid = {(float(a), float(c)) for a in alphas for c in shapes}
    grid |= {(cfg.alpha_deg, act.position), (cfg.drs_alpha_deg, act.drs)}
    return sorted(grid)


def flap_settings(
    cfg: ControllerConfig, act: Actuator, vehicle: Vehicle, plant: AeroModel
) -> list[tuple[float, float]]:
    """A two-wing car's (rear flap, front flap) settings [deg]: ORACLE_FLAP_GRID of each over its position limits,
    Corner Mode (both at their fixed settings), Straight Mode (both at their low-drag stops), DRS, and for each
    rear flap of the grid the front flaps that put the balance on the band's two edges at EDGE_SPEEDS_MPS (the
    balance moves a little with the Reynolds numbers): the settings the band allows with the least drag or the
    most lift lie there, between grid points."""
    front = actuator(cfg, "front_flap_deg")
    rear = np.linspace(act.low, act.high, ORACLE_FLAP_GRID)
    fronts = np.linspace(front.low, front.high, ORACLE_FLAP_GRID)
    grid = {(float(r), float(f)) for r in rear for f in fronts}
    grid |= {(act.position, front.position), (act.low, front.low), (act.drs, front.position)}
    fine = np.linspace(front.low, front.high, 8 * ORACLE_FLAP_GRID + 1)
    for speed in EDGE_SPEEDS_MPS:
        cl_f = front_coefficients_at(vehicle, plant, np.append(fine, front.position), np.full(fine.size + 1, speed))[0]
        flaps = np.append(rear, act.position)
        cl_r = wing_coefficients_at(
            vehicle, plant, np.full(flaps.size, cfg.alpha_deg), flaps, np.full(flaps.size, speed)
        )[0]
        reference = float(vehicle.balance(cl_f[-1], cl_r[-1]))
        for r, cl in zip(rear, cl_r[:-1]):
            shift = vehicle.balance(cl_f[:-1], np.full(fine.shape, cl)) - reference
            for edge in (-cfg.balance_band_pct, cfg.balance_band_pct):
                cross = np.flatnonzero((shift[:-1] - edge) * (shift[1:] - edge) <= 0)
                if cross.size:
                    k = int(cross[0])
                    w = (edge - shift[k]) / (shift[k + 1] - shift[k]) if shift[k + 1] != shift[k] else 0.0
                    grid.add((float(r), float(fine[k] + w * (fine[k + 1] - fine[k]))))
    return sorted(grid)


def _not_dominated(better: list[np.ndarray]) -> list[int]:
    """Settings k not dominated at every node: none other is at least as good in every criterion (rows of each
    array in ``better``, larger is better) and strictly better in one, everywhere."""
    keep = []
    for k in range(len(better[0])):
        ge = np.all([np.all(x >= x[k][None, :], axis=1) for x in better], axis=0)
        gt = np.any([np.all(x > x[k][None, :], axis=1) for x in better], axis=0)
        if not np.any(ge & gt):
            keep.append(k)
    return keep


def _braking_best(cl: np.ndarray, cd: np.ndarray) -> list[int]:
    """Settings not dominated in (more lift, more drag) at every node: what braking can want."""
    keep = []
    for k in range(len(cl)):
        dominates = (cl >= cl[k][None, :]) & (cd >= cd[k][None, :]) & ((cl > cl[k][None, :]) | (cd > cd[k][None, :]))
        if not np.any(np.all(dominates, axis=1)):
            keep.append(k)
    return keep


def _traction_hull(cl: np.ndarray, cd: np.ndarray, rows) -> list[int]:
    """Settings on the lower convex hull of (CL, CD) from the least-drag one to the most-lift one, at the nodes
    `rows` (the lowest, median and highest airspeed). Acceleration is min(power, traction) minus drag: close to
    piecewise linear in (CL, CD) (more lift: more rear load and traction, a little more rolling resistance; more
    drag: less), so its best setting lies on that hull; the settings inside it are never needed."""
    keep: set[int] = set()
    for j in rows:
        points = sorted(range(len(cl)), key=lambda k: (cl[k, j], cd[k, j]))
        hull: list[int] = []
        for k in points:  # monotone chain, lower hull
            while len(hull) >= 2:
                (x1, y1), (x2, y2) = (cl[hull[-2], j], cd[hull[-2], j]), (cl[hull[-1], j], cd[hull[-1], j])
                if (x2 - x1) * (cd[k, j] - y1) - (y2 - y1) * (cl[k, j] - x1) <= 0:
                    hull.pop()
                else:
                    break
            hull.append(k)
        least_drag = min(range(len(hull)), key=lambda i: cd[hull[i], j])
        keep.update(hull[least_drag:])
    return sorted(keep)


def solve_oracle(
    track: Track,
    vehicle: Vehicle,
    cfg: ControllerConfig,
    plant: AeroModel,
    wind: Wind,
    ds_m: float = 5.0,
    start_speed: float = 20.0,
) -> QssLap:
    """The oracle's QSS lap (see the module docstring) on nodes every ds_m [m], from start_speed [m/s] on an open
    track: alpha_deg / shape (and a two-wing car's front_flap_deg) say which of cfg's candidate settings it used at
    each node (the shape actuator is the plant's: camber or flap); an empty log."""
    act = actuator(cfg, shape_input(plant))
    two_wings = vehicle.has_front_wing
    s, kappa, v, t = first_guess(track, vehicle, plant, (cfg.alpha_deg, act.position), ds_m, start_speed)
    # (alpha, shape, front flap) per candidate: a two-wing car keeps alpha and moves both flaps, a single-wing car
    # moves alpha and its shape (its front column is unused)
    if two_wings:
        settings = [(cfg.alpha_deg, r, f) for r, f in flap_settings(cfg, act, vehicle, plant)]
        corner = settings.index((cfg.alpha_deg, act.position, cfg.front_flap_deg))
    else:
        settings = [(a, c, 0.0) for a, c in candidate_settings(cfg, act)]
    n, m = len(s), len(settings)
    alpha_k, shape_k, front_k = (np.repeat(np.array(column), n) for column in zip(*settings))
    area_r, area_f, rolling = vehicle.wing_area, vehicle.front_wing_area, vehicle.cfg.rolling_resistance
    front = None
    for _ in range(ORACLE_ITERATIONS):
        head = np.asarray(wind.headwind(s, t)) * np.ones_like(s)
        air = np.tile(v + head, m)
        re = vehicle.reynolds(np.maximum(v + head, 1.0))  # the Re the coefficients (and the band) are taken at
        cl, cd = (x.reshape(m, n) for x in wing_coefficients_at(vehicle, plant, alpha_k, shape_k, air))
        allowed = np.ones((m, n), dtype=bool)
        if two_wings:
            clf, cdf = (x.reshape(m, n) for x in front_coefficients_at(vehicle, plant, front_k, air))
            shift = np.abs(vehicle.balance(clf, cl) - vehicle.balance(clf[corner], cl[corner])[None, :])
            # a setting outside the band at a node acts there as Corner Mode (shift 0, always allowed): the passes
            # may pick it, and the lap then reports Corner Mode there
            allowed = shift <= cfg.balance_band_pct + 1e-9
            allowed[corner] = True
            cl, cd, clf, cdf = (np.where(allowed, x, x[corner][None, :]) for x in (cl, cd, clf, cdf))
            front = (clf, cdf)
        band = [k for k in range(m) if allowed[k].any()]
        front_cla = [None] * m if front is None else area_f * front[0]
        vlims = np.array([vehicle.cornering_speed_limit(kappa, area_r * cl[k], head, front_cla[k]) for k in range(m)])
        vlim = vlims[band].max(axis=0)
        # among the settings reaching the best cornering limit (a front-limited car: all of them), the least drag
        drag = cd if front is None else area_r * cd + area_f * front[1]
        reach = (vlims >= vlim[None, :] * (1 - 1e-9)) & np.isin(np.arange(m), band)[:, None]
        corner_pick = np.where(reach, drag, np.inf).argmin(axis=0)
        if front is None:
            order = np.argsort(air[:n])
            accel_set = _traction_hull(cl, cd, (int(order[n // 4]), int(order[3 * n // 4])))
            brake_set = _braking_best(cl, cd)
        else:  # lift on either axle helps grip; drag and the rolling resistance lift adds cost power
            front_lift, rear_lift = area_f * front[0][band], area_r * cl[band]
            resist = drag[band] + rolling * (front_lift + rear_lift)
            accel_set = [band[k] for k in _not_dominated([front_lift, rear_lift, -resist])]
            brake_set = [band[k] for k in _not_dominated([front_lift, rear_lift, drag[band]])]
        cands = _Candidates(vehicle, kappa, cl, cd, head, accel_set, brake_set, front)
        v_old = v
        lim = NodeLimits(cands.brake_at, cands.accel_at, cands.brake_all, cands.accel_all)
        v = envelope(s, vlim, track.closed, start_speed, lim)
        t = lap_times(s, v)
        if np.max(np.abs(v - v_old) / v) < RE_TOLERANCE:
            break
    idx = np.arange(n)
    pick = _node_settings(v, corner_pick, cands, track.closed)
    if two_wings:
        pick = np.where(allowed[pick, idx], pick, corner)
    front_n = None if front is None else (front[0][pick, idx], front[1][pick, idx])
    cl_n, cd_n = cl[pick, idx], cd[pick, idx]
    check_limits(vehicle, s, v, kappa, cl_n, cd_n, head, vlim, front_n)
    alpha, shape, flap = (np.array([settings[k][i] for k in pick]) for i in range(3))
    # a single-wing lap's trace keeps the final profile's Reynolds numbers, as it always had
    lap = QssLap(
        s, v, t, alpha, shape, head, cl_n, cd_n, vlim, kappa, track.closed, ControlLog(), re if two_wings else None
    )
    if front_n is not None:
        lap.front_flap_deg, (lap.cl_front, lap.cd_front) = flap, front_n
    return lap


class _Candidates:
    """The node-wise best of the candidate settings for acceleration and for braking (the passes' limits)."""

    def __init__(self, vehicle: Vehicle, kappa, cl, cd, head, accel_set: list[int], brake_set: list[int], front=None):
        # each candidate's node-wise limits (cl, cd: one row per setting; front: a front wing's, the same way),
        # built once per speed profile
        limits = {
            k: node_limits(
                vehicle, kappa, cl[k], cd[k], head, front=None if front is None else (front[0][k], front[1][k])
            )
            for k in sorted({*accel_set, *brake_set})
        }
        self.brake = [(k, limits[k].brake_at) for k in brake_set]
        self.accel = [(k, limits[k].accel_at) for k in accel_set]
        self._brake_all = [limits[k].brake_all for k in brake_set]
        self._accel_all = [limits[k].accel_all for k in accel_set]

    def best(self, i: int, v: float, braking: bool) -> tuple[float, int]:
        """(limit [m/s^2], setting index) of the best candidate at node i and speed v [m/s]."""
        candidates = self.brake if braking else self.accel
        top, pick = -math.inf, candidates[0][0]
        for k, limit_at in candidates:
            a = limit_at(i, v)
            if a > top:
                top, pick = a, k
        return top, pick

    def brake_at(self, i: int, v: float) -> float:
        return self.best(i, v, True)[0]

    def accel_at(self, i: int, v: float) -> float:
        return self.best(i, v, False)[0]

    def brake_all(self, nodes: np.ndarray, v: np.ndarray) -> np.ndarray:
        """brake_at on arrays: the largest candidate limit [m/s^2] at each node and speed [m/s]."""
        return np.max([f(nodes, v) for f in self._brake_all], axis=0)

    def accel_all(self, nodes: np.ndarray, v: np.ndarray) -> np.ndarray:
        """accel_at on arrays."""
        return np.max([f(nodes, v) for f in self._accel_all], axis=0)


def _node_settings(v, corner_pick, cands: _Candidates, closed: bool) -> np.ndarray:
    """The setting at each node, at the node's speed: the best for braking if the car brakes into it (the braking
    pass steps back from that node, with its braking limit) or out of it, the best for acceleration if it
    accelerates out of it, else (at the cornering limit, steady) the corner setting."""
    n = len(v)
    pick = np.array(corner_pick, dtype=int)
    a_seg = np.diff(v**2)
    for i in range(n):
        a_in = a_seg[i - 1] if i > 0 else (a_seg[-1] if closed else 0.0)
        a_out = a_seg[i] if i < n - 1 else (a_seg[0] if closed else 0.0)
        braking = a_in < 0 or a_out < 0
        if braking or a_out > 0:
            pick[i] = cands.best(i % (n - 1) if closed else i, float(v[i]), braking)[1]
    return pick
