"""Two-axle point-mass race car (as TUM's laptime-simulation): per-tyre loads with static, longitudinal and lateral
load transfer, load-sensitive tyres on a friction ellipse per axle, a power unit (engine curve through gears plus an
e-motor, or flat power), rolling resistance, body aero split front/rear and an explicit rear wing whose section
coefficients come from an aero model, corrected for finite span. All the wing's downforce acts on the rear axle.

All force laws live here so the ODE and the quasi-steady solver use exactly the same car.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from aerorom.config import require
from aerorom.simulation.wing import finite_span, lift_slope_factor

AIR_KINEMATIC_VISCOSITY = 1.5e-5  # m^2/s, air near 20 C
MIN_SPEED_FOR_POWER = 1.0  # m/s: below this the power limit P/v is capped (traction limits anyway)
TYRE_LOAD_FLOOR_N = 30.0  # a lifted inner tyre keeps this load (TUM's floor): the load-sensitive mu stays bounded
MU_FLOOR_FRACTION = 0.2  # load sensitivity never takes mu below this fraction of its reference value
DRIVE_TABLE_STEP = 0.05  # m/s: the power unit's wheel force is tabulated on this speed step (the hot path reads it)
DRIVE_TABLE_TOP = 150.0  # m/s


@dataclass
class WingConfig:
    """Rear wing: planform area (all elements), span, element chord (sets Re), lifting-line efficiency."""

    area_m2: float = 0.5
    span_m: float = 1.4
    chord_m: float = 0.2
    span_efficiency: float = 0.95  # Oswald-like e; endplates push it above 1

    def __post_init__(self):
        for key in ("area_m2", "span_m", "chord_m", "span_efficiency"):
            value = getattr(self, key)
            require(math.isfinite(value) and value > 0, f"vehicle.wing.{key} must be a finite number > 0, got {value}")
        require(
            self.span_efficiency <= 3.0,
            f"vehicle.wing.span_efficiency={self.span_efficiency} is not physical (expected 0 < e <= 3)",
        )


@dataclass
class VehicleConfig:
    """Schema of the `vehicle` config group (SI units)."""

    name: str = "default"
    mass_kg: float = 1200.0
    air_density: float = 1.2
    gravity: float = 9.81
    # Power unit: engine (peak) power; with gear_ratios empty it is flat (P/v), otherwise TUM's engine curve:
    # a cubic P(n) through (rpm_begin, P - power_drop), (rpm_max, P, dP/dn = 0), (rpm_end, P - power_drop).
    power_w: float = 400e3
    drivetrain_efficiency: float = 0.9
    engine_power_drop_w: float = 0.0
    engine_rpm_begin: float = 10500.0
    engine_rpm_max: float = 11400.0
    engine_rpm_end: float = 12200.0
    gear_ratios: list[float] = field(default_factory=list)  # tyre revolutions per engine revolution, gear 1 first
    gear_shift_rpm: list[float] = field(default_factory=list)  # the lowest gear below its shift speed is used
    gear_inertia_factors: list[float] = field(default_factory=list)  # rotating masses: wheel force divisor per gear
    tyre_circumference_m: float = 2.073  # rolling circumference at 60 km/h; grows 4.5 % per 200 km/h
    # e-motor: extra mechanical power from emotor_min_speed_mps on (through the same gearbox)
    emotor_power_w: float = 0.0
    emotor_min_speed_mps: float = 27.8
    emotor_efficiency: float = 0.9
    rolling_resistance: float = 0.015
    # Body (everything but the rear wing). Either give the body areas, or the whole-car totals at the fixed wing
    # setting (then the body gets the total minus what the wing makes there at reference_speed_mps).
    body_cda_m2: float | None = 0.75
    body_cla_m2: float | None = 1.5
    total_cda_m2: float | None = None
    total_cla_m2: float | None = None
    # the part of the body lift area on the front axle (null: split like the static weight); the wing is all rear
    front_cla_m2: float | None = None
    reference_speed_mps: float = 55.0
    reference_alpha_deg: float = 15.0
    reference_camber: float = 0.02
    # Geometry: centre of gravity behind the front axle (lf) and ahead of the rear axle (lr), its height, tracks.
    cog_to_front_axle_m: float = 1.3
    cog_to_rear_axle_m: float = 1.3
    cog_height_m: float = 0.0  # 0: no load transfer
    track_front_m: float = 1.6
    track_rear_m: float = 1.6
    driven_axle: str = "both"  # rear | both
    front_brake_weak_side: bool = False  # true: the front axle brakes only as hard as its inner (unloaded) tyre can
    # Tyres: friction coefficients at the reference load per tyre, falling linearly with load (front; rear: null =
    # the same as the front).
    mu_x: float = 1.5
    mu_y: float = 1.6
    mu_x_rear: float | None = None
    mu_y_rear: float | None = None
    tyre_reference_load_n: float = 3000.0
    mu_load_sensitivity: float = 5e-5  # per N of load per tyre
    has_wing: bool = True
    wing: WingConfig = field(default_factory=WingConfig)

    def __post_init__(self):
        positive = (
            "mass_kg",
            "air_density",
            "gravity",
            "drivetrain_efficiency",
            "mu_x",
            "mu_y",
            "tyre_reference_load_n",
            "reference_speed_mps",
            "cog_to_front_axle_m",
            "cog_to_rear_axle_m",
            "track_front_m",
            "track_rear_m",
            "emotor_efficiency",
            "tyre_circumference_m",
        )
        for key in positive:
            value = getattr(self, key)
            require(math.isfinite(value) and value > 0, f"vehicle.{key} must be a finite number > 0, got {value}")
        for key in ("drivetrain_efficiency", "emotor_efficiency"):
            require(getattr(self, key) <= 1.0, f"vehicle.{key} must be in (0, 1], got {getattr(self, key)}")
        for key in ("power_w", "emotor_power_w", "emotor_min_speed_mps", "engine_power_drop_w", "cog_height_m"):
            value = getattr(self, key)
            require(math.isfinite(value) and value >= 0, f"vehicle.{key} must be >= 0, got {value}")
        require(
            self.cog_height_m < self.cog_to_front_axle_m + self.cog_to_rear_axle_m,
            f"vehicle.cog_height_m={self.cog_height_m} is not below the wheelbase: not a car",
        )
        require(
            0 <= self.rolling_resistance < 0.5,
            f"vehicle.rolling_resistance must be in [0, 0.5), got {self.rolling_resistance}",
        )
        require(
            0 <= self.mu_load_sensitivity < 1e-3,
            f"vehicle.mu_load_sensitivity must be in [0, 1e-3) per N, got {self.mu_load_sensitivity}",
        )
        require(
            self.driven_axle in ("rear", "both"), f"vehicle.driven_axle must be rear|both, got {self.driven_axle!r}"
        )
        for key in ("mu_x", "mu_y", "mu_x_rear", "mu_y_rear"):
            value = getattr(self, key)
            require(
                value is None or (math.isfinite(value) and 0 < value <= 4),
                f"vehicle.{key}={value}: tyre friction must be in (0, 4]",
            )
        n_gears = len(self.gear_ratios)
        require(
            len(self.gear_shift_rpm) == n_gears and len(self.gear_inertia_factors) == n_gears,
            f"vehicle.gear_ratios, gear_shift_rpm and gear_inertia_factors need one value per gear, got "
            f"{n_gears}, {len(self.gear_shift_rpm)}, {len(self.gear_inertia_factors)}",
        )
        require(
            all(r > 0 for r in self.gear_ratios) and all(s > 0 for s in self.gear_shift_rpm),
            "vehicle.gear_ratios and gear_shift_rpm must be > 0",
        )
        require(all(f >= 1 for f in self.gear_inertia_factors), "vehicle.gear_inertia_factors must be >= 1")
        require(
            n_gears == 0 or self.engine_rpm_begin < self.engine_rpm_max < self.engine_rpm_end,
            "vehicle: engine_rpm_begin < engine_rpm_max < engine_rpm_end is needed for the engine curve",
        )
        require(
            self.engine_power_drop_w < self.power_w or self.power_w == 0,
            f"vehicle.engine_power_drop_w={self.engine_power_drop_w} must be below power_w={self.power_w}",
        )
        has_body = self.body_cda_m2 is not None and self.body_cla_m2 is not None
        has_total = self.total_cda_m2 is not None and self.total_cla_m2 is not None
        require(
            has_body != has_total,
            "vehicle: give either body_cda_m2+body_cla_m2 or total_cda_m2+total_cla_m2 (set the other pair to null)",
        )
        for key in ("body_cda_m2", "body_cla_m2", "total_cda_m2", "total_cla_m2", "front_cla_m2"):
            value = getattr(self, key)
            require(value is None or (math.isfinite(value) and value >= 0), f"vehicle.{key} must be >= 0, got {value}")
        require(
            not has_total or self.has_wing,
            "vehicle: total_*_m2 splits the car into body + wing, so it needs has_wing=true",
        )


class CarForces(NamedTuple):
    """Forces (N) at one instant; positive drag/rolling oppose motion."""

    downforce: float
    drag: float
    wing_drag: float
    normal: float
    fy_need: float  # lateral force needed to follow the path
    fy_max: float  # largest lateral force both axles can take (demand split by static weight)
    fx_max: float  # braking grip with no lateral load
    fx_grip: float  # traction left after fy_need (driven axles)
    fx_brake: float  # braking grip left after fy_need (both axles)
    drive: float  # power-unit tractive force at the wheels
    rolling: float
    usage_front: float  # lateral share of the front axle's grip used by fy_need
    usage_rear: float


MU_X_FRONT, MU_Y_FRONT, MU_X_REAR, MU_Y_REAR = range(4)  # Vehicle.mu's order

# the scalar methods accel_limits is the array form of: a car that overrides any of them (a subclass, or a method set
# on the instance) and not accel_limits itself gets accel_limits from its own accel_limit, one element at a time
_SCALAR_LIMIT_METHODS = ("accel_limit", "_grip", "steerable_accel", "drive_force")


class Vehicle:
    """The car's force laws; scalar hot paths for the solvers, NumPy for the cornering limit and for accel_limits
    (accel_limit on arrays)."""

    def __init__(self, cfg: VehicleConfig, body_cda_m2: float, body_cla_m2: float):
        self.cfg = c = cfg
        self.name = cfg.name
        self.mass = m = cfg.mass_kg
        self.rho = cfg.air_density
        self.g = cfg.gravity
        self.body_cda = float(body_cda_m2)
        self.body_cla = float(body_cla_m2)
        if self.body_cda < 0 or self.body_cla < 0:
            raise ValueError(
                f"vehicle {cfg.name!r}: the wing alone exceeds the whole-car total (body CdA {self.body_cda:.3f}, "
                f"ClA {self.body_cla:.3f} m^2 would be negative); reduce vehicle.wing.area_m2 or raise the totals"
            )
        lf, lr = c.cog_to_front_axle_m, c.cog_to_rear_axle_m
        wheelbase = lf + lr
        self.share_front = lr / wheelbase  # static weight share = lateral-force share of the front axle
        self.share_rear = lf / wheelbase
        self.cla_front = self.body_cla * self.share_front if c.front_cla_m2 is None else float(c.front_cla_m2)
        self.cla_rear_body = self.body_cla - self.cla_front
        if self.cla_rear_body < -1e-12:
            raise ValueError(
                f"vehicle {cfg.name!r}: front_cla_m2={c.front_cla_m2} exceeds the body's lift area "
                f"{self.body_cla:.3f} m^2 (whole car minus the wing)"
            )
        self.cla_rear_body = max(self.cla_rear_body, 0.0)
        self.has_wing = cfg.has_wing
        w = cfg.wing
        self.wing_area = w.area_m2 if cfg.has_wing else 0.0
        self.wing_chord = w.chord_m
        self.aspect_ratio = w.span_m**2 / w.area_m2
        self.span_efficiency = w.span_efficiency
        self.lift_factor = lift_slope_factor(self.aspect_ratio, self.span_efficiency)
        # per-tyre static loads and load transfer (N per m/s^2 of a_x, a_y)
        self.static_front = 0.5 * m * self.g * self.share_front
        self.static_rear = 0.5 * m * self.g * self.share_rear
        self.k_long = 0.5 * m * c.cog_height_m / wheelbase
        self.k_lat_front = m * self.share_front * c.cog_height_m / c.track_front_m
        self.k_lat_rear = m * self.share_rear * c.cog_height_m / c.track_rear_m
        self.mu = (
            c.mu_x,
            c.mu_y,
            c.mu_x if c.mu_x_rear is None else c.mu_x_rear,
            c.mu_y if c.mu_y_rear is None else c.mu_y_rear,
        )
        self._rear_driven = c.driven_axle == "rear"
        # what the hot paths (_grip, accel_limit) read on every call, computed once: the same products and sums
        # they would form (so the same floats)
        lo = MU_FLOOR_FRACTION
        floors = tuple(lo * mu for mu in self.mu)  # the floored mu_x, mu_y front, rear
        self._grip_constants = (
            c.mu_load_sensitivity,
            c.tyre_reference_load_n,
            *self.mu,
            c.front_brake_weak_side,
            *floors,
        )
        self._half_rho = 0.5 * self.rho
        self._cla_body = self.cla_front + self.cla_rear_body
        self._weight = self.mass * self.g
        self._build_drive_table()

    # ------------------------------------------------------------------------------------------------ power unit
    def _build_drive_table(self) -> None:
        """Largest wheel force of the power unit vs speed, tabulated (the hot paths interpolate it)."""
        c = self.cfg
        v = np.arange(0.0, DRIVE_TABLE_TOP + DRIVE_TABLE_STEP, DRIVE_TABLE_STEP)
        vv = np.maximum(v, MIN_SPEED_FOR_POWER)
        p_em = np.where(v >= c.emotor_min_speed_mps, c.emotor_power_w, 0.0)
        if not c.gear_ratios:
            force = c.drivetrain_efficiency * (c.power_w + p_em) / vv
        else:
            ratios = np.asarray(c.gear_ratios)
            circ = c.tyre_circumference_m * (1.0 + (vv * 3.6 - 60.0) * (0.045 / 200.0))
            revs = vv[:, None] / (circ[:, None] * ratios[None, :])  # engine 1/s in every gear
            below = revs < (np.asarray(c.gear_shift_rpm) / 60.0)[None, :]
            gear = np.where(below.any(axis=1), below.argmax(axis=1), len(ratios) - 1)
            n = revs[np.arange(len(vv)), gear]
            p_ice = self._engine_power(n)
            force = c.drivetrain_efficiency * (p_ice + p_em) / (np.asarray(c.gear_inertia_factors)[gear] * vv)
        self._drive = force.tolist()
        self._drive_array = np.asarray(self._drive, dtype=float)  # the same table for drive_forces
        self._drive_last = len(self._drive) - 2

    def _engine_power(self, n):
        """TUM's engine curve: cubic through the three rpm points, engine speed clamped to [0.75 begin, 1.2 end]."""
        c = self.cfg
        nb, nm, ne = c.engine_rpm_begin / 60, c.engine_rpm_max / 60, c.engine_rpm_end / 60
        a = np.array([[nb**3, nb**2, nb, 1], [3 * nm**2, 2 * nm, 1, 0], [nm**3, nm**2, nm, 1], [ne**3, ne**2, ne, 1]])
        b = np.array([c.power_w - c.engine_power_drop_w, 0.0, c.power_w, c.power_w - c.engine_power_drop_w])
        coef = np.linalg.solve(a, b)
        nn = np.clip(n, 0.75 * nb, 1.2 * ne)
        return np.maximum(((coef[0] * nn + coef[1]) * nn + coef[2]) * nn + coef[3], 0.0)

    def drive_force(self, speed: float) -> float:
        """Largest tractive force (N) of the power unit at this speed (linear in the table)."""
        x = speed / DRIVE_TABLE_STEP
        i = int(x)
        if i > self._drive_last:
            return self._drive[-1]
        d = self._drive
        return d[i] + (x - i) * (d[i + 1] - d[i])

    def drive_forces(self, speed: np.ndarray) -> np.ndarray:
        """drive_force on an array of speeds [m/s] (>= 0): the wheel forces [N], element by element the same floats."""
        d = self._drive_array
        x = speed / DRIVE_TABLE_STEP
        i = x.astype(int)  # int() of a float >= 0: its floor
        below = np.minimum(i, self._drive_last)
        return np.where(i > self._drive_last, d[-1], d[below] + (x - below) * (d[below + 1] - d[below]))

    # ------------------------------------------------------------------------------------------------ aero
    def reynolds(self, airspeed):
        """Wing Reynolds number at this airspeed (the number the aero model is asked at)."""
        return np.abs(airspeed) * self.wing_chord / AIR_KINEMATIC_VISCOSITY

    def wing_coefficients(self, cl_2d, cd_2d):
        """3D wing CL, CD from the section's: lifting-line correction."""
        return finite_span(cl_2d, cd_2d, self.aspect_ratio, self.span_efficiency)

    def wing_point(self, cl_2d: float, cd_2d: float) -> tuple[float, float]:
        """wing_coefficients on floats (the ODE's hot path); same lifting-line formulas."""
        cl = cl_2d * self.lift_factor
        return cl, cd_2d + cl * cl / (math.pi * self.span_efficiency * self.aspect_ratio)

    def axle_downforce(self, airspeed, cl_wing):
        """(front, rear) axle downforce in N; the wing's all on the rear axle (the aero balance moves with it)."""
        q = 0.5 * self.rho * np.asarray(airspeed) * np.abs(airspeed)
        return q * self.cla_front, q * (self.cla_rear_body + self.wing_area * np.asarray(cl_wing))

    # ------------------------------------------------------------------------------------------------ tyres
    def friction(self, tyre_load: float) -> tuple[float, float]:
        """Front (mu_x, mu_y) at this load per tyre: linear load sensitivity, floored at 20 % of nominal."""
        c = self.cfg
        drop = c.mu_load_sensitivity * (tyre_load - c.tyre_reference_load_n)
        return max(c.mu_x - drop, MU_FLOOR_FRACTION * c.mu_x), max(c.mu_y - drop, MU_FLOOR_FRACTION * c.mu_y)

    def _grip(self, q: float, fy: float, wing_cla: float, a_x: float) -> tuple[float, float, float, float, float]:
        """Axle grip at dynamic pressure q, lateral force fy and longitudinal acceleration a_x (load transfer).

        Returns (lateral usage front, rear, traction left, braking left, braking with no lateral load), all in N
        except the usages (lateral demand over the axle's lateral potential; >= 1: the axle slides).
        """
        # the hot path of every solver: plain float arithmetic, no calls (pot(load, mu) = max(mu - sens (load -
        # f0), 0.2 mu) * load, written out per tyre)
        sens, f0, mxf, myf, mxr, myr, weak, lo_mxf, lo_myf, lo_mxr, lo_myr = self._grip_constants
        fy_abs = fy if fy >= 0.0 else -fy
        ay = fy_abs / self.mass
        base_f = self.static_front + 0.5 * q * self.cla_front - self.k_long * a_x
        base_r = self.static_rear + 0.5 * q * (self.cla_rear_body + wing_cla) + self.k_long * a_x
        df, dr = self.k_lat_front * ay, self.k_lat_rear * ay
        fi = base_f - df
        fo = base_f + df
        ri = base_r - dr
        ro = base_r + dr
        floor = TYRE_LOAD_FLOOR_N
        fi = fi if fi > floor else floor
        fo = fo if fo > floor else floor
        ri = ri if ri > floor else floor
        ro = ro if ro > floor else floor
        d_fi, d_fo, d_ri, d_ro = sens * (fi - f0), sens * (fo - f0), sens * (ri - f0), sens * (ro - f0)
        m = myf - d_fi
        py_f = (m if m > lo_myf else lo_myf) * fi
        m = myf - d_fo
        py_f += (m if m > lo_myf else lo_myf) * fo
        m = myr - d_ri
        py_r = (m if m > lo_myr else lo_myr) * ri
        m = myr - d_ro
        py_r += (m if m > lo_myr else lo_myr) * ro
        m = mxf - d_fi
        px_fi = (m if m > lo_mxf else lo_mxf) * fi
        m = mxf - d_fo
        px_f = px_fi + (m if m > lo_mxf else lo_mxf) * fo
        px_f_brake = 2.0 * px_fi if weak else px_f
        m = mxr - d_ri
        px_r = (m if m > lo_mxr else lo_mxr) * ri
        m = mxr - d_ro
        px_r += (m if m > lo_mxr else lo_mxr) * ro
        u_f = fy_abs * self.share_front / py_f
        u_r = fy_abs * self.share_rear / py_r
        ell_f = math.sqrt(1.0 - u_f * u_f) if u_f < 1.0 else 0.0  # axle friction ellipse, exponent 2
        ell_r = math.sqrt(1.0 - u_r * u_r) if u_r < 1.0 else 0.0
        traction = px_r * ell_r if self._rear_driven else px_r * ell_r + px_f * ell_f
        return u_f, u_r, traction, px_f_brake * ell_f + px_r * ell_r, px_f_brake + px_r

    def forces(
        self, speed: float, airspeed: float, kappa: float, cl_wing: float, cd_wing: float, a_x: float = 0.0
    ) -> CarForces:
        """Every force on the car at one instant (floats): the lateral force that following curvature kappa at this
        speed needs, and the grip each direction has left after it with the loads at longitudinal acceleration a_x.
        """
        return self.forces_fy(speed, airspeed, self.mass * speed * speed * kappa, cl_wing, cd_wing, a_x)

    def forces_fy(
        self, speed: float, airspeed: float, fy: float, cl_wing: float, cd_wing: float, a_x: float = 0.0
    ) -> CarForces:
        """``forces`` for a given lateral force fy (N) instead of a curvature (the ODE's driver picks fy)."""
        q = 0.5 * self.rho * airspeed * abs(airspeed)
        wing_cla = self.wing_area * cl_wing
        downforce = q * (self.cla_front + self.cla_rear_body + wing_cla)
        wing_drag = q * self.wing_area * cd_wing
        normal = self.mass * self.g + downforce
        u_f, u_r, traction, braking, brake_max = self._grip(q, fy, wing_cla, a_x)
        fy_max = abs(fy) / max(u_f, u_r) if fy != 0 else math.inf
        return CarForces(
            downforce,
            q * self.body_cda + wing_drag,
            wing_drag,
            normal,
            fy,
            fy_max,
            brake_max,
            traction,
            braking,
            self.drive_force(speed),
            self.cfg.rolling_resistance * normal,
            u_f,
            u_r,
        )

    def accel_limit(
        self, speed: float, airspeed: float, kappa: float, cl_wing: float, cd_wing: float, braking: bool
    ) -> float:
        """Largest acceleration (or, braking, deceleration) in m/s^2 while following curvature kappa at this speed.

        The inner loop of the quasi-steady solver's passes. The loads depend on the acceleration itself
        (longitudinal load transfer), a fixed point a = g(a): two plain steps from a = 0 and Aitken's extrapolation
        of them. g is linear in a while no tyre floor or kink binds (constant mu), so the extrapolation is then the
        exact fixed point (two plain steps alone would be 3 % short for the F1 car's rear-wheel traction, whose
        contraction factor mu_x h / l is 0.18); with load-sensitive mu it is within ~1e-4 of it.
        """
        m = self.mass
        q = self._half_rho * airspeed * abs(airspeed)
        wing_cla = self.wing_area * cl_wing
        fy = m * speed * speed * kappa
        resist = q * (self.body_cda + self.wing_area * cd_wing) + self.cfg.rolling_resistance * (
            self._weight + q * (self._cla_body + wing_cla)
        )
        grip = self._grip
        if braking:
            a1 = (grip(q, fy, wing_cla, 0.0)[3] + resist) / m
            if self.k_long == 0.0:
                return a1
            a2 = (grip(q, fy, wing_cla, -a1)[3] + resist) / m
            return _aitken(a1, a2)
        drive = self.drive_force(speed)
        g1 = grip(q, fy, wing_cla, 0.0)[2]
        a1 = ((drive if drive < g1 else g1) - resist) / m
        if self.k_long == 0.0 or drive <= g1 or a1 <= 0.0:  # power-limited (traction only grows with a > 0)
            return self.steerable_accel(q, fy, wing_cla, a1)
        g2 = grip(q, fy, wing_cla, a1)[2]
        a2 = ((drive if drive < g2 else g2) - resist) / m
        a = _aitken(a1, a2)
        a_power = (drive - resist) / m
        a = a if a < a_power else a_power
        return self.steerable_accel(q, fy, wing_cla, a)

    def steerable_accel(self, q: float, fy: float, wing_cla: float, a_x: float) -> float:
        """a_x, or less if accelerating at a_x unloads the front axle so far that it can no longer carry its share
        of fy (the car would run wide): the front's lateral usage is close to linear in a_x, so one secant step."""
        if a_x <= 0.0 or self.k_long == 0.0:
            return a_x
        u_acc = self._grip(q, fy, wing_cla, a_x)[0]
        if u_acc <= 1.0:
            return a_x
        u_0 = self._grip(q, fy, wing_cla, 0.0)[0]
        if u_0 >= 1.0:
            return 0.0
        return a_x * (1.0 - u_0) / (u_acc - u_0) * (1.0 - 1e-3)

    # accel_limit on arrays: the quasi-steady passes take the steps of every node at its cornering limit at once
    # and check a lap in one go. The operations and their order are those of accel_limit, _grip, steerable_accel
    # and drive_force, with their branches as np.where, so every element is the float the scalar method gives
    # (tests/simulation/test_vehicle.py compares them on every branch); _grip's outputs are computed only where
    # they are used (the passes call this ~50 times a lap on ~1000 nodes).
    def accel_limits(self, speed, airspeed, kappa, cl_wing, cd_wing, braking: bool) -> np.ndarray:
        """accel_limit element by element on arrays of one shape: speed, airspeed [m/s] (finite), kappa [1/m], the
        wing's 3D coefficients; the largest acceleration (braking: deceleration) [m/s^2] at each.

        A subclass may override it together with accel_limit; one that overrides only the scalar methods
        (accel_limit, _grip, steerable_accel, drive_force) is asked through its accel_limit, one element at a time.
        """
        if self._overrides_scalar_limits():
            rows = zip(*(np.asarray(x, dtype=float).tolist() for x in (speed, airspeed, kappa, cl_wing, cd_wing)))
            return np.array([self.accel_limit(v, air, k, cl, cd, braking) for v, air, k, cl, cd in rows], dtype=float)
        m, k_long = self.mass, self.k_long
        q = self._half_rho * airspeed * np.abs(airspeed)
        wing_cla = self.wing_area * cl_wing
        fy_abs = np.abs(m * speed * speed * kappa)
        resist = q * (self.body_cda + self.wing_area * cd_wing) + self.cfg.rolling_resistance * (
            self._weight + q * (self._cla_body + wing_cla)
        )
        # _grip's per-tyre loads before the longitudinal transfer, and the lateral transfer
        ay = fy_abs / m
        base_f = self.static_front + 0.5 * q * self.cla_front
        base_r = self.static_rear + 0.5 * q * (self.cla_rear_body + wing_cla)
        df, dr = self.k_lat_front * ay, self.k_lat_rear * ay
        if braking:
            a1 = (self._braking_grips(base_f, base_r, df, dr, fy_abs) + resist) / m
            if k_long == 0.0:
                return a1
            a_x = -a1
            a2 = (self._braking_grips(base_f - k_long * a_x, base_r + k_long * a_x, df, dr, fy_abs) + resist) / m
            return _aitken_arrays(a1, a2)
        drive = self.drive_forces(speed)
        g1 = self._traction_grips(base_f, base_r, df, dr, fy_abs)
        a1 = (np.where(drive < g1, drive, g1) - resist) / m
        if k_long == 0.0:  # steerable_accel leaves a_x as it is
            return a1
        g2 = self._traction_grips(base_f - k_long * a1, base_r + k_long * a1, df, dr, fy_abs)
        a = _aitken_arrays(a1, (np.where(drive < g2, drive, g2) - resist) / m)
        a_power = (drive - resist) / m
        a = np.where((drive <= g1) | (a1 <= 0.0), a1, np.where(a < a_power, a, a_power))
        # steerable_accel
        u_acc = self._front_usages(base_f - k_long * a, df, fy_abs)
        u_0 = self._front_usages(base_f, df, fy_abs)
        scaled = a * (1.0 - u_0) / np.where(u_acc != u_0, u_acc - u_0, 1.0) * (1.0 - 1e-3)
        return np.where((a <= 0.0) | (u_acc <= 1.0), a, np.where(u_0 >= 1.0, 0.0, scaled))

    def _overrides_scalar_limits(self) -> bool:
        """True if this car has its own version of a method accel_limits transcribes but not of accel_limits."""
        cls, own = type(self), vars(self)
        if "accel_limits" in own or cls.accel_limits is not Vehicle.accel_limits:
            return False
        return any(name in own or getattr(cls, name) is not getattr(Vehicle, name) for name in _SCALAR_LIMIT_METHODS)

    def _tyre_potentials(self, tyre: int, load):
        """_grip's pot(load, mu) [N] on arrays of tyre loads [N]: load-sensitive friction, floored at
        MU_FLOOR_FRACTION, times the load; tyre 0..3: mu_x, mu_y front, mu_x, mu_y rear (as Vehicle.mu)."""
        sens, f0 = self._grip_constants[:2]
        mu_ref, mu_lo = self.mu[tyre], self._grip_constants[7 + tyre]
        mu = mu_ref - sens * (load - f0)
        return np.where(mu > mu_lo, mu, mu_lo) * load

    def _front_usages(self, base_f, df, fy_abs):
        """_grip's lateral usage of the front axle on arrays (base_f [N]: a front tyre's load before the lateral
        transfer df [N]; fy_abs [N] the lateral force)."""
        pot = self._tyre_potentials
        fi, fo = np.maximum(base_f - df, TYRE_LOAD_FLOOR_N), np.maximum(base_f + df, TYRE_LOAD_FLOOR_N)
        return fy_abs * self.share_front / (pot(MU_Y_FRONT, fi) + pot(MU_Y_FRONT, fo))

    def _traction_grips(self, base_f, base_r, df, dr, fy_abs):
        """_grip's traction left after the lateral force [N] (driven axles) on arrays; loads as _front_usages."""
        pot = self._tyre_potentials
        ri, ro = np.maximum(base_r - dr, TYRE_LOAD_FLOOR_N), np.maximum(base_r + dr, TYRE_LOAD_FLOOR_N)
        u_r = fy_abs * self.share_rear / (pot(MU_Y_REAR, ri) + pot(MU_Y_REAR, ro))
        out = (pot(MU_X_REAR, ri) + pot(MU_X_REAR, ro)) * _ellipse(u_r)
        if self._rear_driven:
            return out
        fi, fo = np.maximum(base_f - df, TYRE_LOAD_FLOOR_N), np.maximum(base_f + df, TYRE_LOAD_FLOOR_N)
        u_f = fy_abs * self.share_front / (pot(MU_Y_FRONT, fi) + pot(MU_Y_FRONT, fo))
        return out + (pot(MU_X_FRONT, fi) + pot(MU_X_FRONT, fo)) * _ellipse(u_f)

    def _braking_grips(self, base_f, base_r, df, dr, fy_abs):
        """_grip's braking grip left after the lateral force [N] (both axles) on arrays; loads as _front_usages."""
        pot = self._tyre_potentials
        fi, fo = np.maximum(base_f - df, TYRE_LOAD_FLOOR_N), np.maximum(base_f + df, TYRE_LOAD_FLOOR_N)
        ri, ro = np.maximum(base_r - dr, TYRE_LOAD_FLOOR_N), np.maximum(base_r + dr, TYRE_LOAD_FLOOR_N)
        px_fi = pot(MU_X_FRONT, fi)
        px_f = 2.0 * px_fi if self.cfg.front_brake_weak_side else px_fi + pot(MU_X_FRONT, fo)
        u_f = fy_abs * self.share_front / (pot(MU_Y_FRONT, fi) + pot(MU_Y_FRONT, fo))
        u_r = fy_abs * self.share_rear / (pot(MU_Y_REAR, ri) + pot(MU_Y_REAR, ro))
        return px_f * _ellipse(u_f) + (pot(MU_X_REAR, ri) + pot(MU_X_REAR, ro)) * _ellipse(u_r)

    def grip_usage(self, f: CarForces, fx: float) -> float:
        """Largest share of an axle's friction ellipse used by fx (N, + drive / - brake) on top of f's lateral
        force: the longitudinal force is shared between the axles in proportion to what each has left, so it is
        exactly 1 at the limit and > 1 beyond it (or if there is no grip left at all)."""
        cap = f.fx_grip if fx >= 0 else f.fx_brake
        ratio = abs(fx) / cap if cap > 0 else (0.0 if fx == 0 else math.inf)

        if ratio == math.inf:
            return math.inf

        def on_ellipse(u: float) -> float:
            # an axle at (or past) its lateral limit has nothing left and so takes no share of fx
            if u >= 1.0:
                return u
            return math.sqrt(ratio * ratio * (1.0 - u * u) + u * u)

        if fx >= 0 and self._rear_driven:  # the front axle does not drive: it only carries its lateral share
            return max(f.usage_front, on_ellipse(f.usage_rear))
        return max(on_ellipse(f.usage_front), on_ellipse(f.usage_rear))

    def cornering_speed_limit(self, kappa, wing_cla, headwind=None):
        """Highest steady speed (m/s) on curvature kappa with the wing's lift area wing_cla (m^2) on the rear axle,
        with an optional headwind (m/s; the downforce grows with the airspeed v + headwind, not with v).

        Per axle, with per-tyre loads A + B u +- D u (u = v^2, B the axle's aero, D the lateral transfer per u) and
        mu linear in the load, the axle's lateral potential is a quadratic in u that must cover its share of
        m kappa u: one positive root per axle; the car's limit is the smaller (the axle that slides first). Closed
        form, so it ignores the 30 N inner-tyre floor and the 20 % mu floor (neither binds for these cars). With
        wind the aero areas are scaled by ((v + h) / v)^2 at the current estimate of v: three fixed-point steps
        (each shrinks the error by ~2 h / v, so the third is well within 1e-4 of the limit at the true airspeed).
        """
        v = self._cornering_speed_limit(kappa, wing_cla, 1.0)
        if headwind is None or not np.any(np.asarray(headwind) != 0):
            return v
        head = np.asarray(headwind, dtype=float)
        for _ in range(3):
            finite = np.isfinite(v) & (v > 0)
            v_safe = np.where(finite, v, 1.0)
            air = v_safe + head
            scale = np.where(finite, air * np.abs(air) / (v_safe * v_safe), 1.0)
            v = self._cornering_speed_limit(kappa, wing_cla, scale)
        return v

    def _cornering_speed_limit(self, kappa, wing_cla, aero_scale):
        """cornering_speed_limit with every aero area multiplied by aero_scale (scalar or per node)."""
        c = self.cfg
        kappa = np.abs(np.asarray(kappa, dtype=float))
        k = -c.mu_load_sensitivity
        axles = (
            (
                self.static_front,
                0.25 * self.rho * self.cla_front * aero_scale,
                self.k_lat_front,
                self.mu[1],
                self.share_front,
            ),
            (
                self.static_rear,
                0.25 * self.rho * (self.cla_rear_body + np.asarray(wing_cla, dtype=float)) * aero_scale,
                self.k_lat_rear,
                self.mu[3],
                self.share_rear,
            ),
        )
        u_lim = np.inf
        for a_load, b_aero, k_lat, mu_ref, share in axles:
            d = k_lat * kappa  # lateral load transfer per tyre per unit u (a_y = kappa u)
            m0 = mu_ref - k * c.tyre_reference_load_n
            a2 = 2 * k * (b_aero * b_aero + d * d)
            a1 = 2 * m0 * b_aero + 4 * k * a_load * b_aero - self.mass * kappa * share
            a0 = 2 * m0 * a_load + 2 * k * a_load * a_load
            with np.errstate(divide="ignore", invalid="ignore"):
                root = (-a1 - np.sqrt(np.maximum(a1 * a1 - 4 * a2 * a0, 0.0))) / (2 * a2)
                linear = np.where(a1 < 0, -a0 / a1, np.inf)
                u = np.where(a2 < -1e-300, root, linear)
            u_lim = np.minimum(u_lim, np.where(np.isfinite(u) & (u > 0), u, np.inf))
        u_lim = np.where(kappa > 1e-9, u_lim, np.inf)
        return np.sqrt(u_lim)


def _aitken(a1: float, a2: float) -> float:
    """Fixed point of a = g(a) from the plain iterates a1 = g(0), a2 = g(a1) (Aitken's delta-squared): exact for a
    linear g. Falls back to a2 if the iterates are not those of a contraction (then the step is not trusted)."""
    denom = a2 - 2.0 * a1  # a0 = 0
    if denom == 0.0:
        return a2
    ratio = (a2 - a1) / a1 if a1 != 0.0 else 1.0
    if not -0.5 < ratio < 0.5:  # not a clear contraction: keep the plain iterate
        return a2
    return a2 - (a2 - a1) ** 2 / denom


def _aitken_arrays(a1: np.ndarray, a2: np.ndarray) -> np.ndarray:
    """_aitken element by element (the same floats)."""
    denom = a2 - 2.0 * a1
    ratio = np.where(a1 != 0.0, (a2 - a1) / np.where(a1 != 0.0, a1, 1.0), 1.0)
    extrapolated = a2 - (a2 - a1) ** 2 / np.where(denom != 0.0, denom, 1.0)
    return np.where((denom != 0.0) & (-0.5 < ratio) & (ratio < 0.5), extrapolated, a2)


def _ellipse(usage: np.ndarray) -> np.ndarray:
    """_grip's axle friction ellipse on arrays: the longitudinal share sqrt(1 - u^2) left at lateral usage u < 1."""
    return np.where(usage < 1.0, np.sqrt(np.maximum(1.0 - usage * usage, 0.0)), 0.0)


def body_areas(cfg: VehicleConfig, plant_aero=None) -> tuple[float, float]:
    """Body CdA, ClA: given directly, or the whole-car totals minus the wing at its reference (fixed) setting."""
    if cfg.body_cda_m2 is not None and cfg.body_cla_m2 is not None:
        return cfg.body_cda_m2, cfg.body_cla_m2
    if plant_aero is None:
        raise ValueError(f"vehicle {cfg.name!r} is given as whole-car totals: building it needs the plant aero model")
    probe = Vehicle(dataclasses.replace(cfg, front_cla_m2=None), 0.0, 0.0)  # only its wing geometry is used
    re = float(probe.reynolds(cfg.reference_speed_mps))
    lo, hi = plant_aero.envelope["re"]
    cl2, cd2 = plant_aero.coefficients(
        np.array([cfg.reference_alpha_deg]), np.array([cfg.reference_camber]), np.array([min(max(re, lo), hi)])
    )
    cl3, cd3 = probe.wing_coefficients(cl2, cd2)
    area = cfg.wing.area_m2
    assert cfg.total_cda_m2 is not None and cfg.total_cla_m2 is not None  # VehicleConfig checks one pair is given
    return cfg.total_cda_m2 - area * float(cd3[0]), cfg.total_cla_m2 - area * float(cl3[0])


def build_vehicle(cfg: VehicleConfig, plant_aero=None) -> Vehicle:
    return Vehicle(cfg, *body_areas(cfg, plant_aero))
