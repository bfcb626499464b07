"""Rear-wing controllers: each control step picks the wing's angle of attack and shape for the next period.

The wing has two actuators: its angle of attack alpha (the whole wing) and its shape, the section model's second input:
the camber of a NACA-family wing or the flap deflection of a flapped one (:class:`Actuator`, chosen by the aero
model's envelope). All controllers share them: position limits (which must lie inside the aero model's envelope) and
rate limits, each its own, so from the current position only a small box of settings is reachable within one
period. The active controllers query their aero model (ideally the PI-ROM) vectorised over a grid of that box, at
the Reynolds number the wing currently sees.

A car with a front wing as well (``vehicle=f1_2026``, the 2026 rules) has both main planes fixed and moves the two
flaps: the rear flap (the shape actuator) and the front flap (``front_flap_*`` keys). Every controller then holds
alpha at ``alpha_deg``; ``fixed``, ``drs`` and ``curvature`` leave the front flap at its setting, ``two_mode``
switches both between Corner Mode and Straight Mode in zones found from the racing line (:func:`straight_zones`),
and ``objective`` and ``predictive`` move both within a band of aero balance (``balance_band_pct``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from aerorom.config import require
from aerorom.simulation.aero import AeroModel, shape_input
from aerorom.simulation.track import Track
from aerorom.simulation.vehicle import Vehicle

#: A deceleration [m/s^2] above which a speed profile brakes (two_mode's zones end there): braking is several g,
#: while closing the flaps at top speed with the throttle open slows the car by ~1 m/s^2 at most
BRAKING_DECEL_MPS2 = 5.0

#: Per shape input of the section model, the ControllerConfig keys of the wing's shape actuator: fixed setting,
#: position limits (low, high), rate [per s], DRS 'open' setting, objective grid (see :func:`actuator`).
ACTUATOR_KEYS = {
    "camber": ("camber", "camber_min", "camber_max", "camber_rate_per_s", "drs_camber", "grid_camber"),
    "flap_deg": ("flap_deg", "flap_min_deg", "flap_max_deg", "flap_rate_deg_s", "drs_flap_deg", "grid_flap"),
}
#: The same keys of a front wing's flap (vehicle=f1_2026); its 'open' setting is its low-drag stop (DRS opens only
#: the rear flap; two_mode's Straight Mode opens both flaps to their stops).
FRONT_KEYS = (
    "front_flap_deg",
    "front_flap_min_deg",
    "front_flap_max_deg",
    "front_flap_rate_deg_s",
    "front_flap_min_deg",
    "grid_front_flap",
)


@dataclass
class ControllerConfig:
    """Schema of the `controller` config group.

    The alpha keys set the angle of attack [deg]; the shape actuator is set by the camber keys (a NACA-family wing,
    camber as a chord fraction) or by the flap keys (a flapped section, deflection [deg], + trailing edge down),
    whichever the aero model's input is (:func:`actuator`); the other set is validated but unused.
    """

    kind: str = "objective"
    # fixed setting (also the DRS 'closed' position and the start position)
    alpha_deg: float = 15.0
    camber: float = 0.02
    # actuator position limits (inside the aero model's envelope) and rate limits
    alpha_min_deg: float = -5.0
    alpha_max_deg: float = 15.0
    camber_min: float = 0.0
    camber_max: float = 0.04
    alpha_rate_deg_s: float = 60.0
    camber_rate_per_s: float = 0.12
    # drs: open (low drag) where |kappa| stays below drs_kappa_open over drs_lookahead_m
    drs_alpha_deg: float = 0.0
    drs_camber: float = 0.0
    drs_kappa_open: float = 0.003
    drs_lookahead_m: float = 20.0
    # a flapped wing's flap (the plain flap of the S1223: -10..25 deg in its data): fixed setting, position limits,
    # rate (a small flap moves faster than the whole wing) and DRS 'open' setting, the low-drag stop
    flap_deg: float = 10.0
    flap_min_deg: float = -10.0
    flap_max_deg: float = 25.0
    flap_rate_deg_s: float = 100.0
    drs_flap_deg: float = -10.0
    # curvature / objective: |kappa| at which a section counts fully as a corner
    kappa_ref: float = 0.01
    # curvature: target section lift coefficient scheduled linearly in |kappa| from cl_target_low (straights) to
    # cl_target_high (corners, from kappa_ref on); the angle of attack that gives it is found by inverting the aero
    # model on invert_grid angles over the reachable range (then one regula-falsi step)
    cl_target_low: float = 0.0
    cl_target_high: float = 1.35
    invert_grid: int = 25
    # objective / predictive: J = w_downforce * corner * CL - w_drag * (1 - corner) * CD (3D wing coefficients)
    w_downforce: float = 1.0
    w_drag: float = 20.0
    preview_s: float = 0.8  # predictive: look this far ahead in time (at the current speed)
    grid_alpha: int = 9  # feasible-set resolution of the vectorised query
    grid_camber: int = 5
    grid_flap: int = 5
    # A front wing's flap (vehicle=f1_2026): its fixed setting (Corner Mode), position limits (its low-drag stop is
    # Straight Mode), rate and the predictive controller's points across its reachable range
    front_flap_deg: float = 10.0
    front_flap_min_deg: float = -10.0
    front_flap_max_deg: float = 25.0
    front_flap_rate_deg_s: float = 100.0
    grid_front_flap: int = 5
    # two_mode: Straight Mode zones are runs of the racing line the car drives at full throttle (speed not falling,
    # in the Corner Mode lap) with |lateral acceleration| <= zone_ay_max_mps2 for at least zone_min_length_m; each
    # zone ends at its braking point. Both flaps go to their low-drag stops in a zone (partial: only the front's)
    # and back, each transition taking transition_s, and closing so that they are closed at the braking point.
    zone_ay_max_mps2: float = 10.0
    zone_min_length_m: float = 250.0
    transition_s: float = 0.4
    partial: bool = False
    # predictive (and the oracle) on a car with a front wing: the largest shift of the aero balance (the front
    # axle's share of the downforce) from Corner Mode's at the same speed, in percentage points
    balance_band_pct: float = 2.0
    # predictive: the believed shift is kept this far inside the band, for the deciding model's error in the balance
    # (models/s1223 deciding, the plant's shift came out up to 0.023 points above the believed one on the circuits)
    balance_margin_pct: float = 0.05

    def __post_init__(self):
        kinds = [*CONTROLLERS, *SOLVERS]
        require(self.kind in kinds, f"controller.kind must be one of {'|'.join(kinds)}, got {self.kind!r}")
        # alpha's keys, then each shape actuator's (both sets, whichever the wing uses) and the front flap's:
        # position, limits, rate, drs
        for position, low, high, rate, drs, *_ in (
            ("alpha_deg", "alpha_min_deg", "alpha_max_deg", "alpha_rate_deg_s", "drs_alpha_deg"),
            *ACTUATOR_KEYS.values(),
            FRONT_KEYS,
        ):
            lo, hi = getattr(self, low), getattr(self, high)
            require(lo < hi, f"controller.{low}={lo} must be < {high}={hi}")
            for key in (position, drs):
                v = getattr(self, key)
                require(lo <= v <= hi, f"controller.{key}={v} is outside the actuator limits [{lo}, {hi}]")
            v = getattr(self, rate)
            require(math.isfinite(v) and v > 0, f"controller.{rate} must be a finite number > 0, got {v}")
        for key in ("kappa_ref", "drs_kappa_open"):
            v = getattr(self, key)
            require(math.isfinite(v) and v > 0, f"controller.{key} must be a finite number > 0, got {v}")
        for key in ("w_downforce", "w_drag", "preview_s", "drs_lookahead_m"):
            v = getattr(self, key)
            require(math.isfinite(v) and v >= 0, f"controller.{key} must be >= 0, got {v}")
        require(
            math.isfinite(self.cl_target_low)
            and math.isfinite(self.cl_target_high)
            and self.cl_target_low <= self.cl_target_high,
            f"controller.cl_target_low={self.cl_target_low} must be finite and <= cl_target_high={self.cl_target_high}",
        )
        for key in ("invert_grid", "grid_alpha", "grid_camber", "grid_flap", "grid_front_flap"):
            require(getattr(self, key) >= 2, f"controller.{key} must be >= 2, got {getattr(self, key)}")
        for key in ("zone_ay_max_mps2", "zone_min_length_m", "transition_s"):
            v = getattr(self, key)
            require(math.isfinite(v) and v > 0, f"controller.{key} must be a finite number > 0, got {v}")
        require(
            math.isfinite(self.balance_band_pct) and self.balance_band_pct >= 0,
            f"controller.balance_band_pct must be >= 0 (percentage points), got {self.balance_band_pct}",
        )
        require(
            math.isfinite(self.balance_margin_pct) and 0 <= self.balance_margin_pct <= self.balance_band_pct,
            f"controller.balance_margin_pct must be in [0, balance_band_pct={self.balance_band_pct}], got "
            f"{self.balance_margin_pct}",
        )


@dataclass(frozen=True)
class Actuator:
    """The wing's shape actuator as a controller drives it: one source for every controller and solver.

    ``name`` is the section model's shape input (``camber`` [chord fraction] or ``flap_deg`` [deg]); ``position``
    the fixed setting, ``low``/``high`` the position limits, ``rate`` the largest speed [per s], ``drs`` the DRS
    'open' setting, ``grid`` the objective controller's points across its reachable range; ``keys`` the
    ControllerConfig keys of those six fields (:data:`ACTUATOR_KEYS`), which the errors name.
    """

    name: str
    position: float
    low: float
    high: float
    rate: float
    drs: float
    grid: int
    keys: tuple[str, ...]


def actuator(cfg: ControllerConfig, shape: str) -> Actuator:
    """The shape actuator of ``cfg`` for a section model whose shape input is ``shape`` (``camber`` or
    ``flap_deg``, :func:`~aerorom.simulation.aero.shape_input`): the camber keys or the flap keys; or, for
    ``front_flap_deg``, a front wing's flap (vehicle=f1_2026: :data:`FRONT_KEYS`)."""
    keys = FRONT_KEYS if shape == "front_flap_deg" else ACTUATOR_KEYS.get(shape)
    if keys is None:
        raise ValueError(f"no wing actuator for a section model's shape input {shape!r} ({' | '.join(ACTUATOR_KEYS)})")
    position, low, high, rate, drs, grid = (getattr(cfg, key) for key in keys)
    return Actuator(shape, position, low, high, rate, drs, grid, keys)


@dataclass(frozen=True)
class Observation:
    """What the controller sees at a control instant."""

    s: float  # distance along the track, m
    speed: float  # ground speed, m/s
    airspeed: float  # m/s (wind included): sets the wing's Reynolds number
    alpha_deg: float  # current actuator positions: angle of attack [deg] and shape (camber, or flap [deg])
    shape: float
    front_flap_deg: float | None = None  # a front wing's flap [deg] (None: the car has none)


@dataclass(frozen=True)
class Decision:
    alpha_deg: float  # commanded angle of attack [deg]
    shape: float  # commanded shape: camber [chord fraction] or flap deflection [deg], as the aero model's input
    queries: int  # aero-model points evaluated for this decision
    out_of_envelope: int  # of those, how many lay outside the model's envelope (clipped into it)
    front_flap_deg: float | None = None  # commanded front flap [deg]; None: hold it at its setting (or no front wing)


class WingController:
    """Base: actuator limits and the rate-limited reachable box; subclasses pick a target in it."""

    is_static = False  # True: the setting never changes, so a solver may skip the schedule
    needs_front_wing = False  # True: a strategy of the two-wing car only (two_mode)

    def __init__(self, cfg: ControllerConfig, aero: AeroModel, vehicle: Vehicle, track: Track | None = None):
        self.cfg = cfg
        self.aero = aero
        self.vehicle = vehicle
        self.track = track
        self.actuator = actuator(cfg, shape_input(aero))
        check_limits_in_envelope(cfg, aero)
        # a car with a front wing moves its flaps only: both main planes stay at their angles
        self.front = actuator(cfg, "front_flap_deg") if vehicle.has_front_wing else None
        if self.front is not None:
            check_front_in_envelope(cfg, aero)
        self.zones: list[tuple[float, float]] = []  # Straight Mode zones (two_mode): (start, end) [m]
        self.track_length = math.inf

    def with_track(self, track: Track) -> WingController:
        """The same controller on another track (controllers read curvature from the track they drive)."""
        return type(self)(self.cfg, self.aero, self.vehicle, track)

    @property
    def start_position(self) -> tuple[float, float]:
        """The fixed setting: (alpha [deg], shape)."""
        return self.cfg.alpha_deg, self.actuator.position

    @property
    def start_front(self) -> float | None:
        """The front flap's fixed setting [deg] (Corner Mode), or None for a car without a front wing."""
        return None if self.front is None else self.front.position

    def reachable_box(self, alpha: float, shape: float, dt: float) -> tuple[float, float, float, float]:
        """(alpha lo, alpha hi, shape lo, shape hi): the settings reachable from (alpha [deg], shape) within dt [s],
        each actuator at its own rate and within its own position limits (alpha fixed on a two-wing car)."""
        c, act = self.cfg, self.actuator
        da, dc = c.alpha_rate_deg_s * dt, act.rate * dt
        a_lo, a_hi = (c.alpha_deg, c.alpha_deg) if self.front is not None else (alpha - da, alpha + da)
        return (
            max(c.alpha_min_deg, a_lo),
            min(c.alpha_max_deg, a_hi),
            max(act.low, shape - dc),
            min(act.high, shape + dc),
        )

    def front_range(self, front: float, dt: float) -> tuple[float, float]:
        """The front flap settings [deg] reachable from ``front`` within dt [s]."""
        assert self.front is not None
        step = self.front.rate * dt
        return max(self.front.low, front - step), min(self.front.high, front + step)

    def decide(self, obs: Observation, dt: float) -> Decision:
        a_lo, a_hi, c_lo, c_hi = self.reachable_box(obs.alpha_deg, obs.shape, dt)
        decision = self._decide(obs, a_lo, a_hi, c_lo, c_hi)
        if self.front is None or decision.front_flap_deg is not None:
            return decision
        assert obs.front_flap_deg is not None  # the solvers observe a front wing's flap
        f_lo, f_hi = self.front_range(obs.front_flap_deg, dt)  # a single-wing strategy holds the front flap
        return dataclasses.replace(decision, front_flap_deg=min(max(self.front.position, f_lo), f_hi))

    def plan(self, s: np.ndarray, v: np.ndarray, kappa: np.ndarray, closed: bool, first: bool) -> None:
        """Prepare on the speed profile the solver is about to run the controller along (s [m], v [m/s], kappa
        [1/m] at its nodes; ``first``: the lap's first, the fixed setting's): two_mode finds its zones here; the
        others need nothing."""

    def in_zone(self, s) -> np.ndarray:
        """Whether each distance s [m] lies in a Straight Mode zone (none but two_mode's)."""
        s = np.asarray(s, dtype=float)
        inside = np.zeros(s.shape, dtype=bool)
        for start, length in self.zones:
            d = np.mod(s - start, self.track_length) if math.isfinite(self.track_length) else s - start
            inside |= (d >= 0) & (d <= length)
        return inside

    def _toward(self, target_alpha, target_shape, a_lo, a_hi, c_lo, c_hi) -> Decision:
        return Decision(min(max(target_alpha, a_lo), a_hi), min(max(target_shape, c_lo), c_hi), 0, 0)

    def _kappa(self, s: float, distance: float = 0.0) -> float:
        if self.track is None:
            raise RuntimeError(f"{type(self).__name__} needs a track: use controller.with_track(track)")
        return self.track.max_abs_curvature_ahead(s, distance) if distance > 0 else abs(float(self.track.curvature(s)))

    def corner_weight(self, kappa_abs: float) -> float:
        """0 on a straight, 1 from kappa_ref on: how much this section is a corner."""
        return min(kappa_abs / self.cfg.kappa_ref, 1.0)

    def _decide(self, obs, a_lo, a_hi, c_lo, c_hi) -> Decision:  # pragma: no cover - interface
        raise NotImplementedError


class FixedWing(WingController):
    """The baseline: the wing stays at its fixed setting (the QSS solver needs no schedule for it)."""

    is_static = True

    def _decide(self, obs, a_lo, a_hi, c_lo, c_hi):
        return self._toward(*self.start_position, a_lo, a_hi, c_lo, c_hi)


class DrsWing(WingController):
    """Two positions, as a drag-reduction system: open on straights, closed (fixed setting) where a corner is near.
    A flapped wing's DRS opens the flap to its low-drag stop (drs_flap_deg)."""

    def _decide(self, obs, a_lo, a_hi, c_lo, c_hi):
        c = self.cfg
        straight = self._kappa(obs.s, c.drs_lookahead_m) < c.drs_kappa_open
        target = (c.drs_alpha_deg, self.actuator.drs) if straight else self.start_position
        return self._toward(*target, a_lo, a_hi, c_lo, c_hi)


class CurvatureWing(WingController):
    """Lift scheduled from the local curvature (the source study's iteration 1, on a lift target).

    The shape (camber, or a flap) follows |kappa| linearly (its low limit on straights, its high limit from
    kappa_ref on); the target section CL follows it from cl_target_low to cl_target_high, and the angle of attack is
    the aero model's inverse at the commanded shape and the current Reynolds number: the lowest angle in the
    reachable range whose CL meets the target (the attached-flow branch), else the reachable angle closest to it. So
    the wing setting depends on the model: a ROM that is wrong about CL puts the wing at the wrong angle.
    """

    def __init__(self, cfg, aero, vehicle, track=None):
        super().__init__(cfg, aero, vehicle, track)
        self._unit = np.linspace(0.0, 1.0, cfg.invert_grid)

    def target_cl(self, kappa_abs: float) -> float:
        """The scheduled section lift coefficient (monotone in |kappa|)."""
        c = self.cfg
        return c.cl_target_low + self.corner_weight(kappa_abs) * (c.cl_target_high - c.cl_target_low)

    def invert(self, target: float, shape: float, re: float, a_lo: float, a_hi: float) -> tuple[float, int]:
        """(angle of attack [deg], queries): the model's CL(alpha) = target at this shape and Re within [a_lo, a_hi]
        [deg]."""
        alphas = a_lo + (a_hi - a_lo) * self._unit
        cl = self.aero.coefficients_grid(alphas, np.array([shape]), re)[0][:, 0]
        err = cl - target
        cross = np.flatnonzero(err[:-1] * err[1:] <= 0.0)
        if cross.size == 0:
            return float(alphas[int(np.argmin(np.abs(err)))]), alphas.size
        i = int(cross[0])
        x0, x1, e0, e1 = float(alphas[i]), float(alphas[i + 1]), float(err[i]), float(err[i + 1])
        if e0 == e1:
            return x0, alphas.size
        x = x0 - e0 * (x1 - x0) / (e1 - e0)
        e = self.aero.point(x, shape, re)[0] - target  # one regula-falsi step on the bracket
        if e * e0 < 0:
            x1, e1 = x, e
        else:
            x0, e0 = x, e
        return (x0 - e0 * (x1 - x0) / (e1 - e0) if e1 != e0 else x), alphas.size + 1

    def _decide(self, obs, a_lo, a_hi, c_lo, c_hi):
        act = self.actuator
        kappa = self._kappa(obs.s)
        w = self.corner_weight(kappa)
        shape = min(max(act.low + w * (act.high - act.low), c_lo), c_hi)
        re = float(self.vehicle.reynolds(obs.airspeed))
        alpha, n = self.invert(self.target_cl(kappa), shape, re, a_lo, a_hi)
        lo, hi = self.aero.envelope["re"]
        return Decision(min(max(alpha, a_lo), a_hi), shape, n, 0 if lo <= re <= hi else n)


class ObjectiveWing(WingController):
    """Maximise J = w_df * corner * CL - w_drag * (1 - corner) * CD over the reachable box of (alpha, shape) (the
    study's iteration 3).

    CL and CD are the 3D wing coefficients (lifting-line corrected) from the controller's aero model at the wing's
    current Reynolds number; the box is gridded and queried in one vectorised call.
    """

    def __init__(self, cfg, aero, vehicle, track=None):
        super().__init__(cfg, aero, vehicle, track)
        self._unit_alpha = np.linspace(0.0, 1.0, cfg.grid_alpha)
        self._unit_shape = np.linspace(0.0, 1.0, self.actuator.grid)

    def corner_ahead(self, obs: Observation) -> float:
        return self.corner_weight(self._kappa(obs.s))

    def decide(self, obs: Observation, dt: float) -> Decision:
        if self.front is None:
            return super().decide(obs, dt)
        assert obs.front_flap_deg is not None
        _, _, c_lo, c_hi = self.reachable_box(obs.alpha_deg, obs.shape, dt)
        return self._decide_both(obs, c_lo, c_hi, *self.front_range(obs.front_flap_deg, dt))

    def _decide_both(self, obs: Observation, c_lo: float, c_hi: float, f_lo: float, f_hi: float) -> Decision:
        """Both flaps of a two-wing car: J over the grid of (rear flap, front flap) in their reachable ranges, on the
        two wings' lift and drag areas over the rear wing's (so the weights keep the single-wing J's scale),
        among the settings whose aero balance stays within balance_band_pct (less balance_margin_pct) of Corner
        Mode's at this speed (if none does, the one closest to it)."""
        c, veh = self.cfg, self.vehicle
        assert self.front is not None
        rear = c_lo + (c_hi - c_lo) * self._unit_shape
        front = f_lo + (f_hi - f_lo) * np.linspace(0.0, 1.0, self.front.grid)
        re_r, re_f = float(veh.reynolds(obs.airspeed)), float(veh.front_reynolds(obs.airspeed))
        alpha, front_alpha = np.array([c.alpha_deg]), np.array([veh.cfg.front_alpha_deg])
        # Corner Mode's balance at this speed appended to each wing's grid: one query per wing
        cl2_r, cd2_r = self.aero.coefficients_grid(alpha, np.append(rear, self.actuator.position), re_r)
        cl2_f, cd2_f = self.aero.coefficients_grid(front_alpha, np.append(front, self.front.position), re_f)
        cl_r, cd_r = veh.wing_coefficients(cl2_r[0], cd2_r[0])
        cl_f, cd_f = veh.front_wing_coefficients(cl2_f[0], cd2_f[0])
        reference = float(veh.balance(cl_f[-1], cl_r[-1]))
        cl_r, cd_r, cl_f, cd_f = cl_r[:-1], cd_r[:-1], cl_f[:-1], cd_f[:-1]
        lift = (veh.wing_area * cl_r[:, None] + veh.front_wing_area * cl_f[None, :]) / veh.wing_area
        drag = (veh.wing_area * cd_r[:, None] + veh.front_wing_area * cd_f[None, :]) / veh.wing_area
        w = self.corner_ahead(obs)
        score = c.w_downforce * w * lift - c.w_drag * (1.0 - w) * drag
        shift = np.abs(veh.balance(cl_f[None, :], cl_r[:, None]) - reference)
        inside = shift <= c.balance_band_pct - c.balance_margin_pct
        score = np.where(inside, score, -np.inf) if np.any(inside) else -shift
        i, j = divmod(int(np.argmax(score)), front.size)
        lo, hi = self.aero.envelope["re"]
        n = rear.size + front.size + 2
        outside = sum(0 if lo <= re <= hi else m for re, m in ((re_r, rear.size + 1), (re_f, front.size + 1)))
        return Decision(c.alpha_deg, float(rear[i]), n, outside, float(front[j]))

    def _decide(self, obs, a_lo, a_hi, c_lo, c_hi):
        c = self.cfg
        alphas = a_lo + (a_hi - a_lo) * self._unit_alpha
        shapes = c_lo + (c_hi - c_lo) * self._unit_shape
        re = float(self.vehicle.reynolds(obs.airspeed))
        # the box is inside the actuator limits, which are inside the envelope: only Re can leave it
        lo, hi = self.aero.envelope["re"]
        n = alphas.size * shapes.size
        outside = 0 if lo <= re <= hi else n
        cl2, cd2 = self.aero.coefficients_grid(alphas, shapes, re)
        cl3, cd3 = self.vehicle.wing_coefficients(cl2, cd2)
        w = self.corner_ahead(obs)
        score = c.w_downforce * w * cl3 - c.w_drag * (1.0 - w) * cd3
        i, j = divmod(int(np.argmax(score)), shapes.size)
        return Decision(float(alphas[i]), float(shapes[j]), n, outside)


class PredictiveWing(ObjectiveWing):
    """The objective controller on the curvature ahead (preview_s at the current speed), so the wing is already
    in place, given its rate limits, when braking for a corner starts."""

    def corner_ahead(self, obs: Observation) -> float:
        return self.corner_weight(self._kappa(obs.s, obs.speed * self.cfg.preview_s))


def straight_zones(s, v, kappa, ay_max: float, min_length: float, closed: bool) -> list[tuple[float, float]]:
    """The Straight Mode zones of a lap: (start [m], length [m]) of every run of nodes where the car is at full
    throttle (its speed not falling to the next node) with |a_y| = v^2 |kappa| <= ay_max [m/s^2], at least
    min_length [m] long; each ends at the node where the rule first fails (its braking point, or a corner too fast
    for it). s [m], v [m/s], kappa [1/m] at the solver's nodes; on a closed track node n-1 repeats node 0 and a run
    may cross the line."""
    s, v, kappa = (np.asarray(x, dtype=float) for x in (s, v, kappa))
    m = len(s) - 1 if closed else len(s)
    nxt = np.arange(1, m + 1) % m if closed else np.minimum(np.arange(1, m + 1), m - 1)
    ok = (v[:m] ** 2 * np.abs(kappa[:m]) <= ay_max) & (v[nxt] >= v[:m])
    if not closed:
        ok[-1] = False  # the last node has no segment after it
    length = float(s[-1] - s[0]) if closed else math.inf
    if ok.all():
        return [(float(s[0]), length)]
    first = int(np.argmin(ok))  # a node outside every zone: runs are read from it on, across the line if closed
    order = [(first + k) % m for k in range(m)] if closed else list(range(m))
    zones, run = [], []
    for i in [*order, order[0]]:  # the repeated first node (not ok) closes the last run
        if ok[i]:
            run.append(i)
            continue
        if run:
            start, end = float(s[run[0]]), float(s[run[-1] + 1] if run[-1] + 1 < len(s) else s[-1])
            extent = (end - start) % length if closed else end - start
            if extent >= min_length:
                zones.append((start, extent))
            run = []
    return sorted(zones)


class TwoModeWing(WingController):
    """The 2026 rule as a baseline: Corner Mode (the fixed setting) everywhere except in the Straight Mode zones
    (:func:`straight_zones`, from the lap's Corner Mode profile), where both flaps go to their low-drag stops
    (``partial``: only the front flap, the rear stays closed). Each transition takes ``transition_s``, and the flaps
    start closing that long before a zone's end so they are closed at its braking point."""

    needs_front_wing = True

    def __init__(self, cfg, aero, vehicle, track=None):
        super().__init__(cfg, aero, vehicle, track)
        if self.front is None:
            raise ValueError(
                "controller=two_mode moves a front and a rear flap: it needs a car with a front wing (vehicle=f1_2026)"
            )
        act, front = self.actuator, self.front
        self._corner_zones: list[tuple[float, float]] = []
        self._open = (act.position if cfg.partial else act.low, front.low)
        self._rates = (
            abs(act.position - act.low) / cfg.transition_s,
            abs(front.position - front.low) / cfg.transition_s,
        )
        moving = [(self._rates[1], front.rate, FRONT_KEYS[3])]
        if not cfg.partial:  # the wet mode never moves the rear flap
            moving.insert(0, (self._rates[0], act.rate, act.keys[3]))
        for rate, limit, key in moving:
            if rate > limit * (1 + 1e-12):
                raise ValueError(
                    f"controller.transition_s={cfg.transition_s} needs {rate:g} deg/s, faster than {key}={limit:g}"
                )

    def plan(self, s, v, kappa, closed, first):
        """The zones from the lap's first profile (Corner Mode's), then on every later one each zone ends at that
        profile's braking point if it comes first (less drag, more speed: the car brakes earlier), so the flaps
        are closed when braking starts. Braking is a deceleration of more than BRAKING_DECEL_MPS2: closing the
        flaps at top speed also slows the car a little, and that is not a braking point."""
        c = self.cfg
        if first:
            self.track_length = float(s[-1] - s[0]) if closed else math.inf
            self._corner_zones = straight_zones(s, v, kappa, c.zone_ay_max_mps2, c.zone_min_length_m, closed)
            self.zones = list(self._corner_zones)
            return
        s, v = np.asarray(s, dtype=float), np.asarray(v, dtype=float)
        decel = -np.diff(v**2) / (2.0 * np.diff(s))
        falling = s[:-1][decel > BRAKING_DECEL_MPS2]  # nodes the car brakes from
        zones = []
        for start, length in self._corner_zones:
            d = np.mod(falling - start, self.track_length) if closed else falling - start
            inside = d[(d > 0) & (d <= length)]
            zones.append((start, float(inside.min()) if inside.size else length))
        self.zones = zones

    def straight_mode(self, s: float, speed: float, dt: float) -> bool:
        """In a zone, and farther from its end than the car travels while the flaps close (transition_s at this
        speed) plus one control period dt [s] (the next decision may come that much later), so the flaps are
        closed at the zone's end."""
        for start, length in self.zones:
            d = (s - start) % self.track_length if math.isfinite(self.track_length) else s - start
            if 0 <= d <= length and length - d > speed * (self.cfg.transition_s + dt):
                return True
        return False

    def decide(self, obs: Observation, dt: float) -> Decision:
        assert self.front is not None and obs.front_flap_deg is not None
        straight = self.straight_mode(obs.s, obs.speed, dt)
        targets = self._open if straight else (self.actuator.position, self.front.position)
        rear, front = (
            x + min(max(target - x, -rate * dt), rate * dt)
            for x, target, rate in zip((obs.shape, obs.front_flap_deg), targets, self._rates)
        )
        return Decision(self.cfg.alpha_deg, rear, 0, 0, front)


#: The one registry of wing controllers: ``controller.kind`` -> class.
CONTROLLERS: dict[str, type[WingController]] = {
    "fixed": FixedWing,
    "drs": DrsWing,
    "curvature": CurvatureWing,
    "objective": ObjectiveWing,
    "predictive": PredictiveWing,
    "two_mode": TwoModeWing,
}


def check_limits_in_envelope(cfg: ControllerConfig, aero: AeroModel) -> None:
    """A controller may not be asked to leave its aero model's envelope: its actuator limits (alpha's and those of
    the aero model's shape input) must lie inside it; a ValueError names the key."""
    shape = shape_input(aero)
    _, low, high, *_ = actuator(cfg, shape).keys
    for key, dim in (("alpha_min_deg", "alpha_deg"), ("alpha_max_deg", "alpha_deg"), (low, shape), (high, shape)):
        value, (lo, hi) = getattr(cfg, key), aero.envelope[dim]
        if not (lo - 1e-9 <= value <= hi + 1e-9):
            raise ValueError(
                f"controller.{key}={value} is outside the {aero.name} model's envelope {dim} [{lo:g}, {hi:g}]"
            )


def check_front_in_envelope(cfg: ControllerConfig, aero: AeroModel) -> None:
    """A front wing's flap limits must lie inside its section model's flap envelope (ValueError naming the key)."""
    lo, hi = aero.envelope.get("flap_deg", (math.nan, math.nan))
    for key in ("front_flap_min_deg", "front_flap_max_deg"):
        value = getattr(cfg, key)
        if not (lo - 1e-9 <= value <= hi + 1e-9):
            raise ValueError(
                f"controller.{key}={value} is outside the {aero.name} model's envelope flap_deg [{lo:g}, {hi:g}]"
            )


@dataclass(frozen=True)
class OracleSpec:
    """``controller.kind=oracle``: not a feedback controller but the oracle lap solver (:mod:`.oracle`, QSS only),
    which searches cfg's actuator position limits (rate limits ignored) with the plant's own coefficients; aero is
    only what the lap's belief metrics compare the plant with."""

    cfg: ControllerConfig
    aero: AeroModel


#: ``controller.kind`` values that select a lap solver of their own (see :class:`OracleSpec`), not a controller.
SOLVERS: dict[str, type[OracleSpec]] = {"oracle": OracleSpec}


def build_controller(
    cfg: ControllerConfig, aero: AeroModel, vehicle: Vehicle, track: Track | None = None
) -> WingController | OracleSpec:
    """The wing strategy ``cfg.kind`` selects: a feedback controller from :data:`CONTROLLERS`, or the oracle.

    Parameters
    ----------
    cfg : ControllerConfig
        Validated ``controller`` group (angles in deg, camber as a chord fraction, a flap in deg, rates per s,
        curvatures in 1/m); the aero model's shape input picks the camber or the flap keys (:func:`actuator`).
    aero : AeroModel
        The section model the controller decides with (the PI-ROM, the XFOIL table or the physics model); its
        envelope must contain the actuator's position limits (ValueError naming the key otherwise).
    vehicle : Vehicle
        The car (its wing's lifting-line correction and Reynolds number per m/s of airspeed).
    track : Track, optional
        The track whose curvature [1/m] the controller reads; ``simulate_lap`` sets it to the lap's track.

    Returns
    -------
    WingController or OracleSpec
        A controller that decides every control period, or (``kind=oracle``) the oracle solver's specification.
    """
    if cfg.kind in SOLVERS:
        check_limits_in_envelope(cfg, aero)
        if vehicle.has_front_wing:
            check_front_in_envelope(cfg, aero)
        return SOLVERS[cfg.kind](cfg, aero)
    return CONTROLLERS[cfg.kind](cfg, aero, vehicle, track)
