"""Finite-span wing, vehicle force laws and closed-form steady states."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aerorom.config import ConfigError, to_schema
from aerorom.simulation.vehicle import VehicleConfig, WingConfig, build_vehicle
from aerorom.simulation.wing import finite_span, lift_slope_factor
from tests.helpers.sim import plant


def test_lifting_line_reduces_slope_and_adds_induced_drag():
    f = lift_slope_factor(4.0, 0.9)
    assert f == pytest.approx(1 / (1 + 2 * math.pi / (math.pi * 0.9 * 4.0)))
    assert lift_slope_factor(1e6, 1.0) == pytest.approx(1.0, abs=1e-5)
    cl, cd = finite_span(np.array([0.0, 1.0]), np.array([0.01, 0.02]), 4.0, 0.9)
    assert cl[0] == 0 and cd[0] == pytest.approx(0.01)
    assert cl[1] == pytest.approx(f) and cd[1] == pytest.approx(0.02 + f**2 / (math.pi * 0.9 * 4.0))
    with pytest.raises(ValueError, match="aspect_ratio"):
        lift_slope_factor(-1.0, 0.9)


def test_f1_totals_split_into_body_and_wing_reproduce_the_car():
    cfg = VehicleConfig(
        name="f1",
        mass_kg=733,
        air_density=1.18,
        body_cda_m2=None,
        body_cla_m2=None,
        total_cda_m2=1.56,
        total_cla_m2=4.88,
        wing=WingConfig(area_m2=0.8, span_m=1.0, chord_m=0.18, span_efficiency=1.9),
    )
    car = build_vehicle(cfg, plant())
    re = float(car.reynolds(cfg.reference_speed_mps))
    cl2, cd2 = plant().coefficients(15.0, 0.02, re)
    cl3, cd3 = car.wing_coefficients(cl2, cd2)
    assert car.body_cla + 0.8 * cl3 == pytest.approx(4.88)
    assert car.body_cda + 0.8 * cd3 == pytest.approx(1.56)
    assert 0 < car.body_cla < 4.88 and 0 < car.body_cda < 1.56


def test_tyre_friction_falls_with_load():
    car = build_vehicle(VehicleConfig(mu_x=1.8, mu_y=2.0, mu_load_sensitivity=5e-5))
    mu_x0, mu_y0 = car.friction(4 * 3000.0)
    mu_x1, mu_y1 = car.friction(4 * 5000.0)
    assert (mu_x0, mu_y0) == pytest.approx((1.8, 2.0))
    assert (mu_x1, mu_y1) == pytest.approx((1.8 - 0.1, 2.0 - 0.1))


def test_friction_ellipse_and_power_limit():
    car = build_vehicle(VehicleConfig())
    f = car.forces(30.0, 30.0, 0.0, 1.0, 0.05)
    assert f.fx_grip == pytest.approx(f.fx_max)  # straight: all grip is longitudinal
    assert f.drive == pytest.approx(0.9 * 400e3 / 30.0)
    kappa = 0.5 * f.fy_max / (car.mass * 30.0**2)  # half the lateral grip
    g = car.forces(30.0, 30.0, kappa, 1.0, 0.05)
    assert g.fx_grip == pytest.approx(f.fx_max * math.sqrt(1 - 0.25))


def test_steady_cornering_speed_matches_closed_form():
    """v = sqrt(mu m g R / (m - mu k R)), k = rho/2 ClA, for constant mu (no load sensitivity)."""
    car = build_vehicle(VehicleConfig(mu_load_sensitivity=0.0, mu_y=1.6))
    m, g, R, cla = car.mass, car.g, 60.0, 2.3
    k = 0.5 * car.rho * cla
    expected = math.sqrt(1.6 * m * g * R / (m - 1.6 * k * R))
    assert float(car.cornering_speed_limit(1 / R, cla)) == pytest.approx(expected, rel=1e-9)
    # with load sensitivity the solution still balances mu_y(N) N = m v^2 kappa
    sens = build_vehicle(VehicleConfig(mu_load_sensitivity=5e-5))
    v = float(sens.cornering_speed_limit(1 / R, cla))
    n = sens.mass * sens.g + k * v * v
    assert sens.friction(n)[1] * n == pytest.approx(sens.mass * v * v / R, rel=1e-9)
    assert float(car.cornering_speed_limit(0.0, cla)) == math.inf


@pytest.mark.parametrize(
    "key,value",
    [
        ("mass_kg", -700.0),
        ("air_density", 0.0),
        ("drivetrain_efficiency", 1.3),
        ("rolling_resistance", 0.9),
        ("mu_y", 7.0),
        ("power_w", -1.0),
    ],
)
def test_non_physical_vehicle_is_a_config_error_naming_the_key(key, value):
    with pytest.raises(ConfigError, match=f"vehicle.{key}"):
        to_schema({key: value}, VehicleConfig, "vehicle")


def test_non_physical_wing_is_a_config_error():
    with pytest.raises(ConfigError, match="vehicle.wing.chord_m"):
        to_schema({"wing": {"chord_m": 0.0}}, VehicleConfig, "vehicle")
    with pytest.raises(ConfigError, match="either body"):
        to_schema({"total_cda_m2": 1.5, "total_cla_m2": 4.0}, VehicleConfig, "vehicle")


@pytest.mark.parametrize("speed,kappa", [(20.0, 0.0), (45.0, 0.01), (60.0, 0.004), (30.0, 0.5)])
def test_fast_solver_limits_agree_with_the_force_breakdown(speed, kappa):
    car = build_vehicle(VehicleConfig(mu_load_sensitivity=5e-5))
    f = car.forces(speed, speed + 2.0, kappa, 0.9, 0.06)
    accel = (min(f.drive, f.fx_grip) - f.drag - f.rolling) / car.mass
    brake = (f.fx_grip + f.drag + f.rolling) / car.mass
    assert car.accel_limit(speed, speed + 2.0, kappa, 0.9, 0.06, False) == pytest.approx(accel, rel=1e-12, abs=1e-12)
    assert car.accel_limit(speed, speed + 2.0, kappa, 0.9, 0.06, True) == pytest.approx(brake, rel=1e-12, abs=1e-12)
