"""Lap as an ODE in time (SciPy solve_ivp), with the wing controller in the loop at a fixed control period.

States: distance s along the track, lateral offset n, heading error xi, speed v, the wing actuators' alpha and
shape (camber, or flap), and the energy integrals (propulsive, braking, drag, wing drag, rolling), so the energy
balance is exact up to the integrator's tolerance. The controller decides every period (sample and hold); between
decisions each actuator moves at the constant rate that reaches the command, so it is integrated exactly.

The driver: a lateral path-follower (feed-forward curvature + offset/heading feedback) whose lateral force is
capped by the friction ellipse (lateral first), and a longitudinal speed follower on the forward/backward
envelope of this car with the planned wing schedule (the braking points), capped by power and the ellipse's
remaining longitudinal grip; so the car never uses more grip than the tyres have at their current load.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from aerorom.simulation.aero import AeroModel
from aerorom.simulation.control import Observation, WingController
from aerorom.simulation.record import CarStopped, ControlLog, QssLap, timed_decision
from aerorom.simulation.track import Track
from aerorom.simulation.vehicle import Vehicle
from aerorom.simulation.wind import Wind

# Driver gains: lateral error dynamics d2n/ds2 = -K_N n - K_XI dn/ds (wavelength ~50 m, damping ~0.7);
# speed follower with 0.1 s time constant, on the plan 30 ms ahead (its lag).
K_N = (2 * math.pi / 50.0) ** 2
K_XI = 2 * 0.7 * (2 * math.pi / 50.0)
K_V = 10.0
LOOKAHEAD_S = 0.03  # in braking zones the driver follows the plan this far ahead, so its lag does not make it late
BRAKING_MARGIN = 0.5  # m/s^2 beyond coasting (drag + rolling) that marks the plan as braking
MAX_LAP_FACTOR = 3.0  # give up if a lap takes this many times the planned lap time

S, N, XI, V, ALPHA, SHAPE, E_PROP, E_BRAKE, E_DRAG, E_WING, E_ROLL = range(11)
#: The trace's columns; ``shape`` is the wing's shape setting, named by its actuator in a lap's result (camber, or
#: flap_deg: see lap.simulate_lap)
TRACE_FIELDS = tuple(
    "t s n_m heading_error_rad v alpha_deg shape airspeed re cl_wing cd_wing downforce_n drag_n wing_drag_n rolling_n "
    "fx_n fy_n ax ay kappa grip_usage e_prop_j e_brake_j e_drag_j e_wing_drag_j e_roll_j".split()
)


@dataclass
class OdeLap:
    trace: dict  # TRACE_FIELDS -> np.ndarray, sampled at every control instant and at the finish
    log: ControlLog


class _Dynamics:
    """Right-hand side; the wing's rates are held constant over a control period."""

    def __init__(self, track: Track, vehicle: Vehicle, plant: AeroModel, wind: Wind, plan: QssLap):
        self.track, self.vehicle, self.plant, self.wind, self.plan = track, vehicle, plant, wind, plan
        self.rates = (0.0, 0.0)  # d alpha / dt [deg/s], d shape / dt [1/s, or deg/s for a flap]
        self._ds = float(plan.s[1] - plan.s[0])  # QSS nodes are uniform
        self._plan_v = plan.v.tolist()
        self._plan_slope = (np.diff(plan.v) / self._ds).tolist()
        self.length = track.length

    def _plan(self, s: float) -> tuple[float, float]:
        """Planned speed (linear between nodes) and its slope dv/ds on the segment."""
        s = s % self.length if self.track.closed else min(max(s, 0.0), self.length)
        x = s / self._ds
        i = min(int(x), len(self._plan_slope) - 1)
        return self._plan_v[i] + (x - i) * self._ds * self._plan_slope[i], self._plan_slope[i]

    def evaluate(self, t: float, y):
        veh = self.vehicle
        s, n, xi, v, alpha, shape = y[S], y[N], y[XI], y[V], y[ALPHA], y[SHAPE]
        v = max(v, 0.1)
        kappa = self.track.curvature_at(s)
        head = 0.0 if self.wind.is_calm else self.wind.headwind(s, t)
        air = v + head
        re = float(veh.reynolds(air))
        cl, cd = veh.wing_point(*self.plant.point(alpha, shape, re))
        # lateral: follow the path, capped by the axle that slides first (lateral first)
        denom = 1.0 - n * kappa
        s_dot = v * math.cos(xi) / denom
        kappa_cmd = kappa * math.cos(xi) / denom - K_N * n - K_XI * math.tan(xi)
        fy = veh.mass * v * v * kappa_cmd
        f = veh.forces_fy(v, air, fy, cl, cd)
        # longitudinal: follow the planned speed, capped by power and the axles' grip left (the loads at the
        # resulting acceleration: the same two fixed-point steps as the QSS's accel_limit)
        v_ref, slope = self._plan(s)
        v_ahead, slope_ahead = self._plan(s + v * LOOKAHEAD_S)
        if v_ahead * slope_ahead < -(f.drag + f.rolling) / veh.mass - BRAKING_MARGIN:  # a braking zone is starting
            v_ref, slope = v_ahead, slope_ahead
        fx_cmd = veh.mass * (v_ref * slope + K_V * (v_ref - v)) + f.drag + f.rolling
        a_x = 0.0
        for _ in range(3):  # the loads depend on a_x (longitudinal transfer) and fy (lateral): settle both
            f = veh.forces_fy(v, air, fy, cl, cd, a_x)
            worst = max(f.usage_front, f.usage_rear)
            if worst > 1.0:  # the path asks more than the axle that slides first has: it gets its limit
                fy /= worst * (1.0 + 1e-9)
                f = veh.forces_fy(v, air, fy, cl, cd, a_x)
            fx = min(max(fx_cmd, -f.fx_brake), min(f.drive, f.fx_grip))
            a_x = (fx - f.drag - f.rolling) / veh.mass
            q = 0.5 * veh.rho * air * abs(air)
            a_hold = veh.steerable_accel(q, fy, veh.wing_area * cl, a_x)
            if a_hold < a_x:  # the front axle would run wide: accelerate only as hard as it can still steer
                a_x = a_hold
                fx = veh.mass * a_x + f.drag + f.rolling
        f = veh.forces_fy(v, air, fy, cl, cd, a_x)
        grip = veh.grip_usage(f, fx)
        derivatives = (s_dot, v * math.sin(xi), fy / (veh.mass * v) - kappa * s_dot, a_x, *self.rates)
        powers = (max(fx, 0.0) * v, max(-fx, 0.0) * v, f.drag * v, f.wing_drag * v, f.rolling * v)  # E_PROP..E_ROLL
        forces = (f.downforce, f.drag, f.wing_drag, f.rolling, fx, fy, a_x, fy / veh.mass, kappa, grip)
        return derivatives + powers, (t, s, n, xi, v, alpha, shape, air, re, cl, cd) + forces  # TRACE_FIELDS[:21]

    def __call__(self, t, y):
        return self.evaluate(t, y)[0]


def simulate_ode(
    track: Track,
    vehicle: Vehicle,
    controller: WingController,
    plant: AeroModel,
    wind: Wind,
    plan: QssLap,
    period_s: float = 0.04,
    rtol: float = 1e-5,
    start_speed: float | None = None,
    progress=None,
) -> OdeLap:
    """Integrate one lap (flying lap on a closed track: start at the plan's speed and wing setting at s=0)."""
    dyn = _Dynamics(track, vehicle, plant, wind, plan)
    v0 = float(plan.v[0]) if start_speed is None else float(start_speed)
    if not v0 > 0:
        raise ValueError(f"start speed must be > 0, got {v0}")
    position = (float(plan.alpha_deg[0]), float(plan.shape[0])) if track.closed else controller.start_position
    y = np.array([0.0, 0.0, 0.0, v0, position[0], position[1], 0, 0, 0, 0, 0], dtype=float)
    log = ControlLog()
    rows = []
    t = 0.0
    t_max = MAX_LAP_FACTOR * plan.lap_time + 10.0

    def finish(t_, y_):
        return y_[S] - track.length

    finish.terminal = True  # type: ignore[attr-defined]  # solve_ivp's event attributes
    finish.direction = 1  # type: ignore[attr-defined]
    while t < t_max:
        _, extras = dyn.evaluate(t, y)
        rows.append(extras + tuple(y[E_PROP:]))
        obs = Observation(float(y[S]), float(y[V]), float(extras[7]), float(y[ALPHA]), float(y[SHAPE]))
        decision, seconds = timed_decision(controller, obs, period_s)
        log.record(t, float(y[S]), decision, seconds)
        dyn.rates = ((decision.alpha_deg - y[ALPHA]) / period_s, (decision.shape - y[SHAPE]) / period_s)
        sol = solve_ivp(
            dyn,
            (t, t + period_s),
            y,
            method="RK23",
            rtol=rtol,
            atol=1e-6,
            first_step=period_s * (1 - 1e-9),
            events=finish,
        )
        if sol.status == -1:
            raise RuntimeError(f"ODE integration failed at t={t:.2f} s, s={y[S]:.1f} m: {sol.message}")
        if sol.t_events[0].size:
            t, y = float(sol.t_events[0][0]), sol.y_events[0][0]
            break
        t, y = float(sol.t[-1]), sol.y[:, -1].copy()
        y[ALPHA], y[SHAPE] = decision.alpha_deg, decision.shape  # the constant rate lands exactly on the command
        if y[V] < 0.2:
            raise CarStopped(f"the car stopped at s={y[S]:.1f} m, t={t:.1f} s")
        if progress is not None:
            progress(min(y[S], track.length))
    else:
        raise RuntimeError(
            f"lap not finished after {t:.1f} s (planned {plan.lap_time:.1f} s): "
            f"the driver lost the car at s={y[S]:.1f} m"
        )
    _, extras = dyn.evaluate(t, y)
    rows.append(extras + tuple(y[E_PROP:]))
    columns = np.array(rows, dtype=float).T
    return OdeLap(dict(zip(TRACE_FIELDS, columns)), log)
