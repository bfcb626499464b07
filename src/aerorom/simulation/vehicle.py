"""Two-axle point-mass race car (as TUM's laptime-simulation): per-tyre loads with static, longitudinal and lateral
load transfer, load-sensitive tyres on a friction ellipse per axle, a power unit (engine curve through gears plus an
e-motor, or flat power), rolling resistance, body aero split front/rear and an explicit rear wing whose section
coefficients come from an aero model, corrected for finite span. All the rear wing's downforce acts on the rear axle;
a car may also carry a flapped front wing (``front_wing``, the 2026 F1 car), whose downforce acts on the front axle.

All force laws live here so the ODE and the quasi-steady solver use exactly the same car.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from aerorom.config import require
from aerorom.simulation import kernels
from aerorom.simulation.aero import shape_input

AIR_KINEMATIC_VISCOSITY = 1.5e-5  # m^2/s, air near 20 C
MIN_SPEED_FOR_POWER = 1.0  # m/s: below this the power limit P/v is capped (traction limits anyway)
TYRE_LOAD_FLOOR_N = 30.0  # a lifted inner tyre keeps this load (TUM's floor): the load-sensitive mu stays bounded
MU_FLOOR_FRACTION = 0.2  # load sensitivity never takes mu below this fraction of its reference value
DRIVE_TABLE_STEP = 0.05  # m/s: the power unit's wheel force is tabulated on this speed step (the hot path reads it)
DRIVE_TABLE_TOP = 150.0  # m/s
THIN_AIRFOIL_LIFT_SLOPE = 2.0 * math.pi  # per radian


@dataclass
class WingConfig:
    """Rear wing: planform area (all elements), span, element chord (sets Re), lifting-line efficiency."""

    area_m2: float = 0.5
    span_m: float = 1.4
    chord_m: float = 0.2
    span_efficiency: float = 0.95  # Oswald-like e; endplates push it above 1
    _where = "vehicle.wing"  # the config node the errors name (not a field)

    def __post_init__(self):
        for key in ("area_m2", "span_m", "chord_m", "span_efficiency"):
            value = getattr(self, key)
            require(math.isfinite(value) and value > 0, f"{self._where}.{key} must be a finite number > 0, got {value}")
        require(
            self.span_efficiency <= 3.0,
            f"{self._where}.span_efficiency={self.span_efficiency} is not physical (expected 0 < e <= 3)",
        )


@dataclass
class FrontWingConfig(WingConfig):
    """A front wing's planform, span, element chord and lifting-line efficiency (vehicle=f1_2026)."""

    _where = "vehicle.front_wing"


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
    reference_camber: float = 0.02  # the wing's reference shape: its camber (a NACA-family plant) ...
    reference_flap_deg: float = 10.0  # ... or its flap [deg] (a flapped section's plant), whichever the plant has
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
    # A flapped front wing as well (vehicle=f1_2026): its planform, its main plane's fixed angle of attack [deg] and
    # its flap's reference setting [deg]; the same section as the rear wing (the plant's, a flapped one). With it,
    # front_cla_m2 is the whole car's front-axle lift area with the front wing at that setting, so the car's
    # balance there is the one given. null: the rear wing is the car's only wing.
    front_wing: FrontWingConfig | None = None
    front_alpha_deg: float = 5.0
    reference_front_flap_deg: float = 10.0

    def __post_init__(self):
        for key in ("reference_alpha_deg", "reference_camber", "reference_flap_deg", "front_alpha_deg"):
            value = getattr(self, key)
            require(math.isfinite(value), f"vehicle.{key} must be a finite number, got {value}")
        positive = (
            "mass_kg air_density gravity drivetrain_efficiency mu_x mu_y tyre_reference_load_n reference_speed_mps "
            "cog_to_front_axle_m cog_to_rear_axle_m track_front_m track_rear_m emotor_efficiency tyre_circumference_m"
        ).split()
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
        require(
            self.front_wing is None or (has_total and self.front_cla_m2 is not None),
            "vehicle.front_wing needs total_cda_m2, total_cla_m2 and front_cla_m2 (the whole car at the reference "
            "setting, both wings included)",
        )
        require(
            math.isfinite(self.reference_front_flap_deg),
            f"vehicle.reference_front_flap_deg must be a finite number, got {self.reference_front_flap_deg}",
        )


class CarForces(NamedTuple):
    """Forces (N) at one instant; positive drag/rolling oppose motion."""

    downforce: float
    drag: float
    wing_drag: float  # both wings' (a front wing's too)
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
    downforce_front: float  # the part of downforce on the front axle (the aero balance's numerator)


class Vehicle:
    """The car's force laws: floats for the solvers' hot paths and arrays for the QSS passes (the same floats element
    by element), both through the compiled kernels (aerorom.simulation.kernels) for the grip and the limits; NumPy for
    the cornering limit."""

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
                f"vehicle {cfg.name!r}: the wings alone exceed the whole-car total (body CdA {self.body_cda:.3f}, "
                f"ClA {self.body_cla:.3f} m^2 would be negative); reduce vehicle.wing.area_m2"
                + (" or vehicle.front_wing.area_m2" if cfg.front_wing is not None else "")
                + " or raise the totals"
            )
        lf, lr = c.cog_to_front_axle_m, c.cog_to_rear_axle_m
        wheelbase = lf + lr
        self.share_front = lr / wheelbase  # static weight share = lateral-force share of the front axle
        self.share_rear = lf / wheelbase
        self.cla_front = self.body_cla * self.share_front if c.front_cla_m2 is None else float(c.front_cla_m2)
        self.cla_rear_body = self.body_cla - self.cla_front
        if self.cla_rear_body < -1e-12:
            # with a front wing, build_vehicle has taken its lift area off front_cla_m2 already
            front = (
                f"the body's front lift area {c.front_cla_m2:.3f} m^2 (front_cla_m2 less the front wing's)"
                if cfg.front_wing is not None
                else f"front_cla_m2={c.front_cla_m2}"
            )
            raise ValueError(
                f"vehicle {cfg.name!r}: {front} exceeds the body's lift area {self.body_cla:.3f} m^2 (whole car "
                "minus the wings)"
            )
        self.cla_rear_body = max(self.cla_rear_body, 0.0)
        w = cfg.wing
        self.wing_area = w.area_m2 if cfg.has_wing else 0.0
        self.wing_chord = w.chord_m
        self.aspect_ratio = w.span_m**2 / w.area_m2
        self.span_efficiency = w.span_efficiency
        # Prandtl's lifting line: CL_alpha_3D = CL_alpha_2D / (1 + CL_alpha_2D / (pi e AR)), applied as a factor on the
        # section's lift (which keeps its zero-lift angle and stall shape), plus the induced drag CL^2 / (pi e AR)
        self.lift_factor = 1.0 / (1.0 + THIN_AIRFOIL_LIFT_SLOPE / (math.pi * self.span_efficiency * self.aspect_ratio))
        fw = cfg.front_wing
        self.has_front_wing = fw is not None
        self.front_wing_area = fw.area_m2 if fw is not None else 0.0
        self.front_wing_chord = fw.chord_m if fw is not None else w.chord_m
        self.front_aspect_ratio = fw.span_m**2 / fw.area_m2 if fw is not None else self.aspect_ratio
        self.front_span_efficiency = fw.span_efficiency if fw is not None else self.span_efficiency
        self.front_lift_factor = 1.0 / (
            1.0 + THIN_AIRFOIL_LIFT_SLOPE / (math.pi * self.front_span_efficiency * self.front_aspect_ratio)
        )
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
        self._build_drive_table()
        # the kernels' view of the car: every constant they read, computed once (the same products and sums the
        # force laws would form, so the same floats), keyed by kernels.K_*
        constants = {
            kernels.K_MU_SENS: c.mu_load_sensitivity,
            kernels.K_F0: c.tyre_reference_load_n,
            kernels.K_MU_X_FRONT: self.mu[0],
            kernels.K_MU_Y_FRONT: self.mu[1],
            kernels.K_MU_X_REAR: self.mu[2],
            kernels.K_MU_Y_REAR: self.mu[3],
            kernels.K_WEAK_FRONT_BRAKE: float(c.front_brake_weak_side),
            kernels.K_LO_MU_X_FRONT: MU_FLOOR_FRACTION * self.mu[0],
            kernels.K_LO_MU_Y_FRONT: MU_FLOOR_FRACTION * self.mu[1],
            kernels.K_LO_MU_X_REAR: MU_FLOOR_FRACTION * self.mu[2],
            kernels.K_LO_MU_Y_REAR: MU_FLOOR_FRACTION * self.mu[3],
            kernels.K_MASS: self.mass,
            kernels.K_STATIC_FRONT: self.static_front,
            kernels.K_STATIC_REAR: self.static_rear,
            kernels.K_CLA_FRONT: self.cla_front,
            kernels.K_CLA_REAR_BODY: self.cla_rear_body,
            kernels.K_LONG: self.k_long,
            kernels.K_LAT_FRONT: self.k_lat_front,
            kernels.K_LAT_REAR: self.k_lat_rear,
            kernels.K_SHARE_FRONT: self.share_front,
            kernels.K_SHARE_REAR: self.share_rear,
            kernels.K_REAR_DRIVEN: float(self._rear_driven),
            kernels.K_HALF_RHO: 0.5 * self.rho,
            kernels.K_WING_AREA: self.wing_area,
            kernels.K_BODY_CDA: self.body_cda,
            kernels.K_ROLLING: c.rolling_resistance,
            kernels.K_WEIGHT: self.mass * self.g,
            kernels.K_CLA_BODY: self.cla_front + self.cla_rear_body,
            kernels.K_TYRE_FLOOR: TYRE_LOAD_FLOOR_N,
            kernels.K_DRIVE_STEP: DRIVE_TABLE_STEP,
            kernels.K_FRONT_WING_AREA: self.front_wing_area,
        }
        assert sorted(constants) == list(range(kernels.N_CONSTANTS))
        self._kernel_constants = np.array([constants[i] for i in range(kernels.N_CONSTANTS)], dtype=float)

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
            # TUM's engine curve: a cubic through the three rpm points, engine speed clamped to [0.75 begin, 1.2 end]
            nb, nm, ne = c.engine_rpm_begin / 60, c.engine_rpm_max / 60, c.engine_rpm_end / 60
            a = np.array(
                [[nb**3, nb**2, nb, 1], [3 * nm**2, 2 * nm, 1, 0], [nm**3, nm**2, nm, 1], [ne**3, ne**2, ne, 1]]
            )
            b = np.array([c.power_w - c.engine_power_drop_w, 0.0, c.power_w, c.power_w - c.engine_power_drop_w])
            coef = np.linalg.solve(a, b)
            nn = np.clip(revs[np.arange(len(vv)), gear], 0.75 * nb, 1.2 * ne)
            p_ice = np.maximum(((coef[0] * nn + coef[1]) * nn + coef[2]) * nn + coef[3], 0.0)
            force = c.drivetrain_efficiency * (p_ice + p_em) / (np.asarray(c.gear_inertia_factors)[gear] * vv)
        self._drive_array = np.ascontiguousarray(force, dtype=float)

    def drive_force(self, speed: float) -> float:
        """Largest tractive force [N] of the power unit at this speed [m/s] (>= 0; linear in the table)."""
        return kernels.drive_force(self._kernel_constants, self._drive_array, speed)

    def drive_forces(self, speed) -> np.ndarray:
        """drive_force on an array of speeds [m/s] (>= 0): the wheel forces [N], element by element."""
        speed = np.asarray(speed, dtype=float)
        flat = kernels.drive_forces_along(
            self._kernel_constants, self._drive_array, np.ascontiguousarray(speed.ravel())
        )
        return flat.reshape(speed.shape)

    def reynolds(self, airspeed):
        """Wing Reynolds number at this airspeed (the number the aero model is asked at)."""
        return np.abs(airspeed) * self.wing_chord / AIR_KINEMATIC_VISCOSITY

    def wing_coefficients(self, cl_2d, cd_2d):
        """3D wing CL, CD from the section's (arrays): lifting-line lift factor and induced drag."""
        cl = np.asarray(cl_2d, dtype=float) * self.lift_factor
        return cl, np.asarray(cd_2d, dtype=float) + cl**2 / (math.pi * self.span_efficiency * self.aspect_ratio)

    def front_reynolds(self, airspeed):
        """The front wing's Reynolds number at this airspeed [m/s] (its own chord)."""
        return np.abs(airspeed) * self.front_wing_chord / AIR_KINEMATIC_VISCOSITY

    def front_wing_coefficients(self, cl_2d, cd_2d):
        """The front wing's 3D CL, CD from its section's (arrays): its own span and efficiency."""
        cl = np.asarray(cl_2d, dtype=float) * self.front_lift_factor
        induced = cl**2 / (math.pi * self.front_span_efficiency * self.front_aspect_ratio)
        return cl, np.asarray(cd_2d, dtype=float) + induced

    def balance(self, cl_front, cl_wing):
        """The aero balance [%]: the front axle's share of the car's downforce with the front wing at its 3D
        cl_front and the rear wing at cl_wing (arrays; dynamic pressure cancels)."""
        front = self.cla_front + self.front_wing_area * np.asarray(cl_front, dtype=float)
        total = front + self.cla_rear_body + self.wing_area * np.asarray(cl_wing, dtype=float)
        return 100.0 * front / total

    def wing_point(self, cl_2d: float, cd_2d: float) -> tuple[float, float]:
        """wing_coefficients on floats (the ODE's hot path)."""
        cl = cl_2d * self.lift_factor
        return cl, cd_2d + cl * cl / (math.pi * self.span_efficiency * self.aspect_ratio)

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
        """``forces`` for a given lateral force fy (N) instead of a curvature (the ODE's driver picks fy; the ODE
        drives single-wing cars, so no front wing here)."""
        q = 0.5 * self.rho * airspeed * abs(airspeed)
        wing_cla = self.wing_area * cl_wing
        grips = kernels.grip(self._kernel_constants, q, fy, wing_cla, 0.0, a_x)  # the axles' usages and grip left
        fy_max = abs(fy) / max(grips[0], grips[1]) if fy != 0 else math.inf
        return self._car_forces(q, fy, wing_cla, cd_wing, 0.0, 0.0, grips, fy_max, self.drive_force(speed))

    def _car_forces(self, q, fy, wing_cla, cd_wing, front_cla, cd_front, grips, fy_max, drive) -> CarForces:
        """CarForces from q [Pa], fy [N], the rear wing's lift area wing_cla [m^2] and cd_wing, a front wing's
        front_cla [m^2] and cd_front (0.0 without one: each sum then keeps its single-wing float), kernels.grip's
        five, fy_max [N] and drive [N]: floats (forces_fy) or arrays (forces_along) alike, with the same operations."""
        downforce_front = q * (self.cla_front + front_cla)
        downforce = q * (self.cla_front + self.cla_rear_body + wing_cla + front_cla)
        wing_drag = q * self.wing_area * cd_wing + q * self.front_wing_area * cd_front
        normal = self.mass * self.g + downforce
        drag, rolling = q * self.body_cda + wing_drag, self.cfg.rolling_resistance * normal
        u_f, u_r, traction, braking, brake_max = grips
        return CarForces(
            downforce,
            drag,
            wing_drag,
            normal,
            fy,
            fy_max,
            brake_max,
            traction,
            braking,
            drive,
            rolling,
            u_f,
            u_r,
            downforce_front,
        )

    def accel_limit(
        self,
        speed: float,
        airspeed: float,
        kappa: float,
        cl_wing: float,
        cd_wing: float,
        braking: bool,
        cl_front: float = 0.0,
        cd_front: float = 0.0,
    ) -> float:
        """Largest acceleration (or, braking, deceleration) [m/s^2] while following curvature kappa [1/m] at this
        speed and airspeed [m/s] with the rear wing's 3D coefficients and a front wing's (see kernels.accel_limit):
        the inner loop of the quasi-steady solver's passes."""
        return kernels.accel_limit(
            self._kernel_constants,
            self._drive_array,
            speed,
            airspeed,
            kappa,
            cl_wing,
            cd_wing,
            cl_front,
            cd_front,
            braking,
        )

    def steerable_accel(self, q: float, fy: float, wing_cla: float, a_x: float) -> float:
        """a_x [m/s^2], or less if the front axle, unloaded by accelerating at a_x, could no longer carry its share of
        fy (see kernels.steerable_accel; the ODE's, for a single-wing car)."""
        return kernels.steerable_accel(self._kernel_constants, q, fy, wing_cla, 0.0, a_x)

    def accel_limits(
        self, speed, airspeed, kappa, cl_wing, cd_wing, braking: bool, cl_front=0.0, cd_front=0.0
    ) -> np.ndarray:
        """accel_limit element by element on arrays of one shape: speed, airspeed [m/s] (finite), kappa [1/m], the
        wings' 3D coefficients; the largest acceleration (braking: deceleration) [m/s^2] at each."""
        arrays = np.broadcast_arrays(
            *(np.asarray(x, dtype=float) for x in (speed, airspeed, kappa, cl_wing, cd_wing, cl_front, cd_front))
        )
        v, air, k, cl, cd, clf, cdf = (np.ascontiguousarray(x.ravel()) for x in arrays)
        flat = kernels.accel_limits_along(
            self._kernel_constants, self._drive_array, v, air, k, cl, cd, clf, cdf, braking
        )
        return flat.reshape(arrays[0].shape)

    def forces_along(self, speed, airspeed, kappa, cl_wing, cd_wing, a_x=0.0, cl_front=0.0, cd_front=0.0) -> CarForces:
        """``forces`` on arrays of one shape (speed, airspeed [m/s], kappa [1/m], the wings' 3D coefficients, a_x
        [m/s^2]): a CarForces of arrays, element by element the floats ``forces`` gives (the QSS trace's path)."""
        speed, airspeed, kappa, cl_wing, cd_wing, a_x, cl_front, cd_front = np.broadcast_arrays(
            *(np.asarray(x, dtype=float) for x in (speed, airspeed, kappa, cl_wing, cd_wing, a_x, cl_front, cd_front))
        )
        fy = self.mass * speed * speed * kappa
        q = 0.5 * self.rho * airspeed * np.abs(airspeed)
        wing_cla = self.wing_area * cl_wing
        front_cla = self.front_wing_area * cl_front
        flat = (np.ascontiguousarray(x.ravel()) for x in (q, fy, wing_cla, front_cla, a_x))
        grips = kernels.grips_along(self._kernel_constants, *flat).reshape((5, *q.shape))
        fy_max = np.where(fy != 0, np.abs(fy) / np.where(fy != 0, np.maximum(grips[0], grips[1]), 1.0), math.inf)
        return self._car_forces(
            q, fy, wing_cla, cd_wing, front_cla, cd_front, tuple(grips), fy_max, self.drive_forces(speed)
        )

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

    def grip_usages(self, f: CarForces, fx) -> np.ndarray:
        """grip_usage on arrays: f a CarForces of arrays (forces_along), fx [N] (+ drive / - brake) of their shape;
        element by element the floats grip_usage gives."""
        fx = np.asarray(fx, dtype=float)
        usage_front, usage_rear = np.asarray(f.usage_front, dtype=float), np.asarray(f.usage_rear, dtype=float)
        cap = np.where(fx >= 0, f.fx_grip, f.fx_brake)
        fx_abs = np.abs(fx)
        ratio = np.where(cap > 0, fx_abs / np.where(cap > 0, cap, 1.0), np.where(fx == 0, 0.0, math.inf))

        def on_ellipse(u: np.ndarray) -> np.ndarray:  # as grip_usage's: an axle past its lateral limit keeps u
            return np.where(u >= 1.0, u, np.sqrt(ratio * ratio * (1.0 - u * u) + u * u))

        # np.where computes both branches: the rows it discards (u >= 1, or no grip left: inf * 0) may be NaN
        with np.errstate(invalid="ignore"):
            front = np.where((fx >= 0) & self._rear_driven, usage_front, on_ellipse(usage_front))
            usage = np.maximum(front, on_ellipse(usage_rear))
        return np.where(ratio == math.inf, math.inf, usage)

    def cornering_speed_limit(self, kappa, wing_cla, headwind=None, front_cla=None):
        """Highest steady speed (m/s) on curvature kappa with the wing's lift area wing_cla (m^2) on the rear axle
        (and a front wing's front_cla on the front axle), with an optional headwind (m/s; the downforce grows with
        the airspeed v + headwind, not with v).

        Per axle, with per-tyre loads A + B u +- D u (u = v^2, B the axle's aero, D the lateral transfer per u) and
        mu linear in the load, the axle's lateral potential is a quadratic in u that must cover its share of
        m kappa u: one positive root per axle; the car's limit is the smaller (the axle that slides first). Closed
        form, so it ignores the 30 N inner-tyre floor and the 20 % mu floor (neither binds for these cars). With
        wind the aero areas are scaled by ((v + h) / v)^2 at the current estimate of v: three fixed-point steps
        (each shrinks the error by ~2 h / v, so the third is well within 1e-4 of the limit at the true airspeed).
        """
        v = self._cornering_speed_limit(kappa, wing_cla, 1.0, front_cla)
        if headwind is None or not np.any(np.asarray(headwind) != 0):
            return v
        head = np.asarray(headwind, dtype=float)
        for _ in range(3):
            finite = np.isfinite(v) & (v > 0)
            v_safe = np.where(finite, v, 1.0)
            air = v_safe + head
            scale = np.where(finite, air * np.abs(air) / (v_safe * v_safe), 1.0)
            v = self._cornering_speed_limit(kappa, wing_cla, scale, front_cla)
        return v

    def _cornering_speed_limit(self, kappa, wing_cla, aero_scale, front_cla=None):
        """cornering_speed_limit with every aero area multiplied by aero_scale (scalar or per node)."""
        c = self.cfg
        kappa = np.abs(np.asarray(kappa, dtype=float))
        k = -c.mu_load_sensitivity
        cla_front = self.cla_front if front_cla is None else self.cla_front + np.asarray(front_cla, dtype=float)
        b_front = 0.25 * self.rho * cla_front * aero_scale
        b_rear = 0.25 * self.rho * (self.cla_rear_body + np.asarray(wing_cla, dtype=float)) * aero_scale
        axles = (
            (self.static_front, b_front, self.k_lat_front, self.mu[1], self.share_front),
            (self.static_rear, b_rear, self.k_lat_rear, self.mu[3], self.share_rear),
        )
        u_lim: np.ndarray | float = np.inf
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


def build_vehicle(cfg: VehicleConfig, plant_aero=None) -> Vehicle:
    """The car of the validated ``vehicle`` config group.

    Parameters
    ----------
    cfg : VehicleConfig
        Mass [kg], power [W], tyre friction, geometry [m], aero areas [m^2] and the wing (area [m^2], span and
        chord [m]); either the body's own drag and lift areas or the whole car's (``total_cda_m2``,
        ``total_cla_m2``, measured with the wing at its reference setting).
    plant_aero : AeroModel, optional
        The wing's plant (the XFOIL table). Needed when the config gives whole-car areas: the wing's share at the
        reference setting (``reference_alpha_deg`` [deg] and ``reference_camber`` [chord fraction], or
        ``reference_flap_deg`` [deg] for a flapped section's plant, at ``reference_speed_mps`` [m/s]) is taken off
        to leave the body's, so the whole car has those areas with the wing at that setting, whatever the section.

    Returns
    -------
    Vehicle
        The car, with its body drag and lift areas [m^2].
    """
    if cfg.body_cda_m2 is not None and cfg.body_cla_m2 is not None:
        return Vehicle(cfg, cfg.body_cda_m2, cfg.body_cla_m2)
    if plant_aero is None:
        raise ValueError(f"vehicle {cfg.name!r} is given as whole-car totals: building it needs the plant aero model")
    if cfg.front_wing is not None and shape_input(plant_aero) != "flap_deg":
        raise ValueError(
            f"vehicle {cfg.name!r} has a flapped front wing: its plant must be a flapped section's table "
            "(wing=s1223), not a camber family's"
        )
    shape = cfg.reference_flap_deg if shape_input(plant_aero) == "flap_deg" else cfg.reference_camber
    cla, cda = _wing_areas(cfg, cfg.wing, cfg.reference_alpha_deg, shape, plant_aero)
    assert cfg.total_cda_m2 is not None and cfg.total_cla_m2 is not None  # VehicleConfig checks one pair is given
    body_cda, body_cla = cfg.total_cda_m2 - cda, cfg.total_cla_m2 - cla
    if cfg.front_wing is None:
        return Vehicle(cfg, body_cda, body_cla)
    # the front wing at its reference setting: taken off the totals and off the front axle's lift area, so the car
    # there has the totals and the front share it is given
    front_cla, front_cda = _wing_areas(
        cfg, cfg.front_wing, cfg.front_alpha_deg, cfg.reference_front_flap_deg, plant_aero
    )
    assert cfg.front_cla_m2 is not None  # VehicleConfig requires it with a front wing
    if cfg.front_cla_m2 < front_cla:
        raise ValueError(
            f"vehicle {cfg.name!r}: the front wing alone exceeds front_cla_m2={cfg.front_cla_m2} (it makes "
            f"{front_cla:.3f} m^2 at its reference setting); reduce vehicle.front_wing.area_m2"
        )
    body = dataclasses.replace(cfg, front_cla_m2=cfg.front_cla_m2 - front_cla)
    return Vehicle(body, body_cda - front_cda, body_cla - front_cla)


def _wing_areas(cfg: VehicleConfig, wing: WingConfig, alpha_deg: float, shape: float, plant) -> tuple[float, float]:
    """A wing's lift and drag areas [m^2] (planform times its 3D CL, CD) at alpha [deg] and the shape at the
    reference speed: the plant's section coefficients at the wing's Reynolds number (clipped into the table)
    through the lifting line of a one-wing probe car with that wing's geometry."""
    probe = Vehicle(dataclasses.replace(cfg, front_cla_m2=None, front_wing=None, wing=wing), 0.0, 0.0)
    lo, hi = plant.envelope["re"]
    re = min(max(float(probe.reynolds(cfg.reference_speed_mps)), lo), hi)
    cl2, cd2 = plant.coefficients(np.array([alpha_deg]), np.array([shape]), np.array([re]))
    cl3, cd3 = probe.wing_coefficients(cl2, cd2)
    return wing.area_m2 * float(cl3[0]), wing.area_m2 * float(cd3[0])
