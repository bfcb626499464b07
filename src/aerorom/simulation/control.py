"""Rear-wing controllers: each control step picks the wing's angle of attack and shape for the next period.

The wing has two actuators: its angle of attack alpha (the whole wing) and its shape, the section model's second input:
the camber of a NACA-family wing or the flap deflection of a flapped one (:class:`Actuator`, chosen by the aero
model's envelope). All controllers share them: position limits (which must lie inside the aero model's envelope) and
rate limits, each its own, so from the current position only a small box of settings is reachable within one
period. The active controllers query their aero model (ideally the PI-ROM) vectorised over a grid of that box, at
the Reynolds number the wing currently sees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aerorom.config import require
from aerorom.simulation.aero import AeroModel, shape_input
from aerorom.simulation.track import Track
from aerorom.simulation.vehicle import Vehicle

#: Per shape input of the section model, the ControllerConfig keys of the wing's shape actuator: fixed setting,
#: position limits (low, high), rate [per s], DRS 'open' setting, objective grid (see :func:`actuator`).
ACTUATOR_KEYS = {
    "camber": ("camber", "camber_min", "camber_max", "camber_rate_per_s", "drs_camber", "grid_camber"),
    "flap_deg": ("flap_deg", "flap_min_deg", "flap_max_deg", "flap_rate_deg_s", "drs_flap_deg", "grid_flap"),
}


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

    def __post_init__(self):
        kinds = [*CONTROLLERS, *SOLVERS]
        require(self.kind in kinds, f"controller.kind must be one of {'|'.join(kinds)}, got {self.kind!r}")
        # alpha's keys, then each shape actuator's (both sets, whichever the wing uses): position, limits, rate, drs
        for position, low, high, rate, drs, *_ in (
            ("alpha_deg", "alpha_min_deg", "alpha_max_deg", "alpha_rate_deg_s", "drs_alpha_deg"),
            *ACTUATOR_KEYS.values(),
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
        require(self.invert_grid >= 2, f"controller.invert_grid must be >= 2, got {self.invert_grid}")
        require(
            self.grid_alpha >= 2 and self.grid_camber >= 2,
            f"controller.grid_alpha/grid_camber must be >= 2, got {self.grid_alpha}, {self.grid_camber}",
        )
        require(self.grid_flap >= 2, f"controller.grid_flap must be >= 2, got {self.grid_flap}")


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
    ``flap_deg``, :func:`~aerorom.simulation.aero.shape_input`): the camber keys or the flap keys."""
    keys = ACTUATOR_KEYS.get(shape)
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


@dataclass(frozen=True)
class Decision:
    alpha_deg: float  # commanded angle of attack [deg]
    shape: float  # commanded shape: camber [chord fraction] or flap deflection [deg], as the aero model's input
    queries: int  # aero-model points evaluated for this decision
    out_of_envelope: int  # of those, how many lay outside the model's envelope (clipped into it)


class WingController:
    """Base: actuator limits and the rate-limited reachable box; subclasses pick a target in it."""

    is_static = False  # True: the setting never changes, so a solver may skip the schedule

    def __init__(self, cfg: ControllerConfig, aero: AeroModel, vehicle: Vehicle, track: Track | None = None):
        self.cfg = cfg
        self.aero = aero
        self.vehicle = vehicle
        self.track = track
        self.actuator = actuator(cfg, shape_input(aero))
        check_limits_in_envelope(cfg, aero)

    def with_track(self, track: Track) -> WingController:
        """The same controller on another track (controllers read curvature from the track they drive)."""
        return type(self)(self.cfg, self.aero, self.vehicle, track)

    @property
    def start_position(self) -> tuple[float, float]:
        """The fixed setting: (alpha [deg], shape)."""
        return self.cfg.alpha_deg, self.actuator.position

    def reachable_box(self, alpha: float, shape: float, dt: float) -> tuple[float, float, float, float]:
        """(alpha lo, alpha hi, shape lo, shape hi): the settings reachable from (alpha [deg], shape) within dt [s],
        each actuator at its own rate and within its own position limits."""
        c, act = self.cfg, self.actuator
        da, dc = c.alpha_rate_deg_s * dt, act.rate * dt
        return (
            max(c.alpha_min_deg, alpha - da),
            min(c.alpha_max_deg, alpha + da),
            max(act.low, shape - dc),
            min(act.high, shape + dc),
        )

    def decide(self, obs: Observation, dt: float) -> Decision:
        a_lo, a_hi, c_lo, c_hi = self.reachable_box(obs.alpha_deg, obs.shape, dt)
        return self._decide(obs, a_lo, a_hi, c_lo, c_hi)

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


#: The one registry of wing controllers: ``controller.kind`` -> class.
CONTROLLERS: dict[str, type[WingController]] = {
    "fixed": FixedWing,
    "drs": DrsWing,
    "curvature": CurvatureWing,
    "objective": ObjectiveWing,
    "predictive": PredictiveWing,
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
        return SOLVERS[cfg.kind](cfg, aero)
    return CONTROLLERS[cfg.kind](cfg, aero, vehicle, track)
