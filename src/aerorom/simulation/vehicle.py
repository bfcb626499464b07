"""Point-mass race car: tyre friction ellipse with load sensitivity, power limit, rolling resistance, body aero and
an explicit rear wing whose section coefficients come from an aero model and are corrected for finite span.

All force laws live here so the ODE and the quasi-steady solver use exactly the same car.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from aerorom.config import require
from aerorom.simulation.wing import finite_span, lift_slope_factor

AIR_KINEMATIC_VISCOSITY = 1.5e-5  # m^2/s, air near 20 C
MIN_SPEED_FOR_POWER = 1.0  # m/s: below this the power limit P/v is capped (traction limits anyway)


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
    power_w: float = 400e3
    drivetrain_efficiency: float = 0.9
    rolling_resistance: float = 0.015
    # Body (everything but the rear wing). Either give the body areas, or the whole-car totals at the fixed wing
    # setting (then the body gets the total minus what the wing makes there at reference_speed_mps).
    body_cda_m2: float | None = 0.75
    body_cla_m2: float | None = 1.5
    total_cda_m2: float | None = None
    total_cla_m2: float | None = None
    reference_speed_mps: float = 55.0
    reference_alpha_deg: float = 15.0
    reference_camber: float = 0.02
    # Tyres: friction coefficients at the reference load per tyre, falling linearly with load.
    mu_x: float = 1.5
    mu_y: float = 1.6
    tyre_reference_load_n: float = 3000.0
    mu_load_sensitivity: float = 5e-5  # per N of load per tyre
    n_tyres: int = 4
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
        )
        for key in positive:
            value = getattr(self, key)
            require(math.isfinite(value) and value > 0, f"vehicle.{key} must be a finite number > 0, got {value}")
        require(
            self.drivetrain_efficiency <= 1.0,
            f"vehicle.drivetrain_efficiency must be in (0, 1], got {self.drivetrain_efficiency}",
        )
        require(math.isfinite(self.power_w) and self.power_w >= 0, f"vehicle.power_w must be >= 0, got {self.power_w}")
        require(
            0 <= self.rolling_resistance < 0.5,
            f"vehicle.rolling_resistance must be in [0, 0.5), got {self.rolling_resistance}",
        )
        require(
            0 <= self.mu_load_sensitivity < 1e-3,
            f"vehicle.mu_load_sensitivity must be in [0, 1e-3) per N, got {self.mu_load_sensitivity}",
        )
        require(self.n_tyres in (3, 4, 6), f"vehicle.n_tyres must be 3, 4 or 6, got {self.n_tyres}")
        for key in ("mu_x", "mu_y"):
            require(
                getattr(self, key) <= 4, f"vehicle.{key}={getattr(self, key)}: tyre friction above 4 is not physical"
            )
        has_body = self.body_cda_m2 is not None and self.body_cla_m2 is not None
        has_total = self.total_cda_m2 is not None and self.total_cla_m2 is not None
        require(
            has_body != has_total,
            "vehicle: give either body_cda_m2+body_cla_m2 or total_cda_m2+total_cla_m2 (set the other pair to null)",
        )
        for key in ("body_cda_m2", "body_cla_m2", "total_cda_m2", "total_cla_m2"):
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
    fy_max: float  # lateral grip (ellipse semi-axis)
    fx_max: float  # longitudinal grip with no lateral load
    fx_grip: float  # longitudinal grip left after fy_need
    drive: float  # power-limited tractive force
    rolling: float


class Vehicle:
    """The car's force laws, vectorised over NumPy arrays (scalars work too)."""

    def __init__(self, cfg: VehicleConfig, body_cda_m2: float, body_cla_m2: float):
        self.cfg = cfg
        self.name = cfg.name
        self.mass = cfg.mass_kg
        self.rho = cfg.air_density
        self.g = cfg.gravity
        self.body_cda = float(body_cda_m2)
        self.body_cla = float(body_cla_m2)
        if self.body_cda < 0 or self.body_cla < 0:
            raise ValueError(
                f"vehicle {cfg.name!r}: the wing alone exceeds the whole-car total (body CdA {self.body_cda:.3f}, "
                f"ClA {self.body_cla:.3f} m^2 would be negative); reduce vehicle.wing.area_m2 or raise the totals"
            )
        self.has_wing = cfg.has_wing
        w = cfg.wing
        self.wing_area = w.area_m2 if cfg.has_wing else 0.0
        self.wing_chord = w.chord_m
        self.aspect_ratio = w.span_m**2 / w.area_m2
        self.span_efficiency = w.span_efficiency
        self.lift_factor = lift_slope_factor(self.aspect_ratio, self.span_efficiency)
        c = cfg
        self._consts = (
            self.mass,
            self.mass * self.g,
            0.5 * self.rho,
            self.body_cla,
            self.body_cda,
            self.wing_area,
            c.rolling_resistance,
            float(c.n_tyres),
            c.tyre_reference_load_n,
            c.mu_load_sensitivity,
            c.mu_x,
            c.mu_y,
            c.drivetrain_efficiency * c.power_w,
        )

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

    # ------------------------------------------------------------------------------------------------ tyres
    def friction(self, normal_load: float) -> tuple[float, float]:
        """(mu_x, mu_y) at this total normal load: linear load sensitivity per tyre, floored at 20 % of nominal."""
        c = self.cfg
        drop = c.mu_load_sensitivity * (normal_load / c.n_tyres - c.tyre_reference_load_n)
        return max(c.mu_x - drop, 0.2 * c.mu_x), max(c.mu_y - drop, 0.2 * c.mu_y)

    def forces(self, speed: float, airspeed: float, kappa: float, cl_wing: float, cd_wing: float) -> CarForces:
        """Every force on the car at one instant (floats; the hot path of both solvers).

        The lateral force is what following curvature kappa at this speed needs; ``fx_grip`` is the longitudinal
        force left on the friction ellipse after it (0 when the corner needs more than the tyres have).
        """
        c = self.cfg
        q = 0.5 * self.rho * airspeed * abs(airspeed)
        downforce = q * (self.body_cla + self.wing_area * cl_wing)
        wing_drag = q * self.wing_area * cd_wing
        drag = q * self.body_cda + wing_drag
        normal = self.mass * self.g + downforce
        mu_x, mu_y = self.friction(normal)
        fy_need = self.mass * speed * speed * kappa
        fy_max = mu_y * normal
        used = min(abs(fy_need) / fy_max, 1.0)
        fx_grip = mu_x * normal * math.sqrt(1.0 - used * used)
        drive = c.drivetrain_efficiency * c.power_w / max(speed, MIN_SPEED_FOR_POWER)
        return CarForces(
            downforce,
            drag,
            wing_drag,
            normal,
            fy_need,
            fy_max,
            mu_x * normal,
            fx_grip,
            drive,
            c.rolling_resistance * normal,
        )

    def accel_limit(
        self, speed: float, airspeed: float, kappa: float, cl_wing: float, cd_wing: float, braking: bool
    ) -> float:
        """Largest acceleration (or, braking, deceleration) in m/s^2 while following curvature kappa at this speed.

        The same laws as ``forces`` (power, friction ellipse after the lateral force, drag, rolling resistance)
        with the car's constants pre-extracted: it is the inner loop of the quasi-steady solver's passes.
        """
        m, weight, q_half, body_cla, body_cda, area, crr, n_tyres, load_ref, sens, mu_x0, mu_y0, p_wheel = self._consts
        q = q_half * airspeed * abs(airspeed)
        normal = weight + q * (body_cla + area * cl_wing)
        resist = q * (body_cda + area * cd_wing) + crr * normal
        drop = sens * (normal / n_tyres - load_ref)
        mu_x = mu_x0 - drop if mu_x0 - drop > 0.2 * mu_x0 else 0.2 * mu_x0
        mu_y = mu_y0 - drop if mu_y0 - drop > 0.2 * mu_y0 else 0.2 * mu_y0
        used = abs(m * speed * speed * kappa) / (mu_y * normal)
        fx_grip = mu_x * normal * math.sqrt(1.0 - used * used) if used < 1.0 else 0.0
        if braking:
            return (fx_grip + resist) / m
        drive = p_wheel / (speed if speed > MIN_SPEED_FOR_POWER else MIN_SPEED_FOR_POWER)
        return ((drive if drive < fx_grip else fx_grip) - resist) / m

    def cornering_speed_limit(self, kappa, cla_total):
        """Highest steady speed on curvature kappa with whole-car lift area cla_total (load-sensitive tyres).

        Solves mu_y(N) N = m v^2 |kappa| with N = m g + k v^2, k = rho/2 ClA, and mu_y linear in N: a quadratic in v^2.
        """
        kappa = np.abs(np.asarray(kappa, dtype=float))
        k = 0.5 * self.rho * np.asarray(cla_total, dtype=float)
        c = self.cfg
        sens = c.mu_load_sensitivity / c.n_tyres  # d mu / d N_total
        mu0 = c.mu_y + c.mu_load_sensitivity * c.tyre_reference_load_n  # mu at zero load
        w = self.mass * self.g
        # (mu0 - sens N) N - m kappa u = 0 with N = w + k u  ->  a u^2 + b u + c = 0, a <= 0 < c: one positive root
        a = -sens * k**2
        b = mu0 * k - 2 * sens * w * k - self.mass * kappa
        c0 = mu0 * w - sens * w**2
        with np.errstate(divide="ignore", invalid="ignore"):
            root = (-b - np.sqrt(np.maximum(b**2 - 4 * a * c0, 0.0))) / (2 * a)
            linear = np.where(b < 0, -c0 / b, np.inf)
            u = np.where(a < -1e-300, root, linear)
        u = np.where((kappa > 1e-9) & np.isfinite(u) & (u > 0), u, np.inf)
        return np.sqrt(u)


def body_areas(cfg: VehicleConfig, plant_aero=None) -> tuple[float, float]:
    """Body CdA, ClA: given directly, or the whole-car totals minus the wing at its reference (fixed) setting."""
    if cfg.body_cda_m2 is not None:
        return cfg.body_cda_m2, cfg.body_cla_m2
    if plant_aero is None:
        raise ValueError(f"vehicle {cfg.name!r} is given as whole-car totals: building it needs the plant aero model")
    probe = Vehicle(cfg, 0.0, 0.0)
    re = float(probe.reynolds(cfg.reference_speed_mps))
    lo, hi = plant_aero.envelope["re"]
    cl2, cd2 = plant_aero.coefficients(
        np.array([cfg.reference_alpha_deg]), np.array([cfg.reference_camber]), np.array([min(max(re, lo), hi)])
    )
    cl3, cd3 = probe.wing_coefficients(cl2, cd2)
    area = cfg.wing.area_m2
    return cfg.total_cda_m2 - area * float(cd3[0]), cfg.total_cla_m2 - area * float(cl3[0])


def build_vehicle(cfg: VehicleConfig, plant_aero=None) -> Vehicle:
    return Vehicle(cfg, *body_areas(cfg, plant_aero))
