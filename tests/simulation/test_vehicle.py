"""Finite-span wing, vehicle force laws and closed-form steady states."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aerorom.simulation.vehicle import VehicleConfig, WingConfig, build_vehicle
from tests.helpers.sim import branch_cars, plant


def test_lifting_line_reduces_slope_and_adds_induced_drag():
    car = build_vehicle(VehicleConfig(wing=WingConfig(area_m2=1.0, span_m=2.0, span_efficiency=0.9)))  # AR 4
    f = car.lift_factor
    assert f == pytest.approx(1 / (1 + 2 * math.pi / (math.pi * 0.9 * 4.0)))
    long = build_vehicle(VehicleConfig(wing=WingConfig(area_m2=1e-3, span_m=31.6, span_efficiency=1.0)))
    assert long.lift_factor == pytest.approx(1.0, abs=1e-5)
    cl, cd = car.wing_coefficients(np.array([0.0, 1.0]), np.array([0.01, 0.02]))
    assert cl[0] == 0 and cd[0] == pytest.approx(0.01)
    assert cl[1] == pytest.approx(f) and cd[1] == pytest.approx(0.02 + f**2 / (math.pi * 0.9 * 4.0))
    assert car.wing_point(1.0, 0.02) == (cl[1], cd[1])  # the ODE's float path: the same floats
    with pytest.raises(ValueError, match="vehicle.wing.span_m"):
        WingConfig(span_m=-1.0)


@pytest.mark.slow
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


def two_axle(**overrides):
    """A two-axle car with load transfer, RWD, different front/rear tyres and an aero balance of its own."""
    base = dict(
        mass_kg=800.0,
        body_cda_m2=1.2,
        body_cla_m2=3.5,
        front_cla_m2=1.8,
        cog_to_front_axle_m=1.9,
        cog_to_rear_axle_m=1.6,
        cog_height_m=0.33,
        track_front_m=1.6,
        track_rear_m=1.55,
        driven_axle="rear",
        mu_x=1.6,
        mu_y=1.8,
        mu_x_rear=1.9,
        mu_y_rear=2.1,
        mu_load_sensitivity=0.0,
        power_w=600e3,
    )
    base.update(overrides)
    return build_vehicle(VehicleConfig(**base))


def axle_closed_form_speed(car, kappa, wing_cla):
    """Constant mu: each axle carries its static-weight share of m v^2 kappa with mu_y times its load (lateral
    transfer only moves load between its tyres); v^2 = mu W_axle / (share m kappa - mu rho/2 ClA_axle)."""
    half_rho = 0.5 * car.rho
    front = (
        car.mu[1] * 2 * car.static_front / (car.share_front * car.mass * kappa - car.mu[1] * half_rho * car.cla_front)
    )
    rear_cla = car.cla_rear_body + wing_cla
    rear = car.mu[3] * 2 * car.static_rear / (car.share_rear * car.mass * kappa - car.mu[3] * half_rho * rear_cla)
    return math.sqrt(front), math.sqrt(rear)


def test_front_limited_steady_cornering_matches_the_axle_closed_form():
    car = two_axle()
    kappa, wing_cla = 1 / 60.0, 0.6
    v_front, v_rear = axle_closed_form_speed(car, kappa, wing_cla)
    assert v_front < v_rear  # this balance: the front slides first
    v = float(car.cornering_speed_limit(kappa, wing_cla))
    assert v == pytest.approx(v_front, rel=1e-9)
    f = car.forces(v, v, kappa, wing_cla / car.wing_area, 0.05)
    assert f.usage_front == pytest.approx(1.0, rel=1e-9) and f.usage_rear < 1.0
    # load-sensitive tyres: the front axle's potential (per tyre, with lateral transfer) is used exactly at the limit
    sens = two_axle(mu_load_sensitivity=5e-5)
    v = float(sens.cornering_speed_limit(kappa, wing_cla))
    f = sens.forces(v, v, kappa, wing_cla / sens.wing_area, 0.05)
    assert max(f.usage_front, f.usage_rear) == pytest.approx(1.0, rel=1e-9)
    assert v < v_front  # load sensitivity and lateral transfer cost grip
    assert float(car.cornering_speed_limit(0.0, wing_cla)) == math.inf


def test_aero_balance_moves_with_the_rear_wing():
    """Rear-limited with a small wing: more wing -> faster, up to the balance; beyond it the front limits and more
    wing changes nothing (the corner speed is the front axle's closed form)."""
    car = two_axle(front_cla_m2=2.6)
    kappa = 1 / 60.0
    speeds = [float(car.cornering_speed_limit(kappa, cla)) for cla in (0.0, 0.3, 0.6)]
    for cla, v in zip((0.0, 0.3, 0.6), speeds):
        assert v == pytest.approx(min(axle_closed_form_speed(car, kappa, cla)), rel=1e-9)
    assert speeds[0] < speeds[1] < speeds[2]
    f = car.forces(speeds[0], speeds[0], kappa, 0.0, 0.05)
    assert f.usage_rear == pytest.approx(1.0, rel=1e-9) and f.usage_front < 1.0
    big = [float(car.cornering_speed_limit(kappa, cla)) for cla in (3.0, 5.0)]
    v_front = axle_closed_form_speed(car, kappa, 0.0)[0]
    assert big == pytest.approx([v_front, v_front], rel=1e-9)


def test_traction_limited_acceleration_from_low_speed():
    """RWD at 5 m/s on a straight: a m = mu_x,r (W_r + q ClA_r + m h a / l) - resist, solved for a."""
    car = two_axle()
    v, cl, cd = 5.0, 1.0, 0.1
    q = 0.5 * car.rho * v * v
    wheelbase = car.cfg.cog_to_front_axle_m + car.cfg.cog_to_rear_axle_m
    load_rear = car.mass * car.g * car.share_rear + q * (car.cla_rear_body + car.wing_area * cl)
    downforce = q * (car.body_cla + car.wing_area * cl)
    resist = q * (car.body_cda + car.wing_area * cd) + car.cfg.rolling_resistance * (car.mass * car.g + downforce)
    mu = car.mu[2]
    expected = (mu * load_rear - resist) / (car.mass - mu * car.mass * car.cfg.cog_height_m / wheelbase)
    assert car.drive_force(v) > mu * load_rear * 1.5  # power is not what limits here
    assert car.accel_limit(v, v, 0.0, cl, cd, False) == pytest.approx(expected, rel=1e-9)
    # at speed the power unit limits: eta P / v
    fast = car.forces(80.0, 80.0, 0.0, cl, cd)
    assert fast.drive == pytest.approx(0.9 * 600e3 / 80.0)
    assert fast.drive < fast.fx_grip


def test_braking_uses_both_axles_with_load_transfer():
    """d m = mu_x,f (W_f + m h d / l) + mu_x,r (W_r - m h d / l) + resist: the front gains what the rear loses."""
    car = two_axle()
    v, cl, cd = 40.0, 1.0, 0.1
    q = 0.5 * car.rho * v * v
    wheelbase = car.cfg.cog_to_front_axle_m + car.cfg.cog_to_rear_axle_m
    load_front = car.mass * car.g * car.share_front + q * car.cla_front
    load_rear = car.mass * car.g * car.share_rear + q * (car.cla_rear_body + car.wing_area * cl)
    downforce = load_front + load_rear - car.mass * car.g
    resist = q * (car.body_cda + car.wing_area * cd) + car.cfg.rolling_resistance * (car.mass * car.g + downforce)
    mu_f, mu_r = car.mu[0], car.mu[2]
    transfer = car.mass * car.cfg.cog_height_m / wheelbase
    expected = (mu_f * load_front + mu_r * load_rear + resist) / (car.mass - transfer * (mu_f - mu_r))
    assert car.accel_limit(v, v, 0.0, cl, cd, True) == pytest.approx(expected, rel=1e-9)
    straight = car.forces(v, v, 0.0, cl, cd)
    assert straight.fx_brake == pytest.approx(straight.fx_max)  # no lateral load: the whole ellipse brakes
    cornering = car.forces(v, v, 0.5 / 60.0, cl, cd)
    assert cornering.fx_brake < straight.fx_brake


@pytest.mark.parametrize("speed,kappa", [(20.0, 0.0), (45.0, 0.01), (60.0, 0.004), (30.0, 0.5)])
def test_fast_solver_limits_agree_with_the_force_breakdown(speed, kappa):
    car = build_vehicle(VehicleConfig(mu_load_sensitivity=5e-5))
    f = car.forces(speed, speed + 2.0, kappa, 0.9, 0.06)
    accel = (min(f.drive, f.fx_grip) - f.drag - f.rolling) / car.mass
    brake = (f.fx_grip + f.drag + f.rolling) / car.mass
    assert car.accel_limit(speed, speed + 2.0, kappa, 0.9, 0.06, False) == pytest.approx(accel, rel=1e-12, abs=1e-12)
    assert car.accel_limit(speed, speed + 2.0, kappa, 0.9, 0.06, True) == pytest.approx(brake, rel=1e-12, abs=1e-12)


# ------------------------------------------------------------------ accel_limits: accel_limit on arrays


def _random_states(n, seed=0):
    """Node states from standing to beyond the power table's top speed, straight (kappa exactly 0) to far past the
    cornering limit (no grip left), lift and drag over the wing's range, head- and tailwind."""
    rng = np.random.default_rng(seed)
    v = rng.uniform(0.3, 160.0, n)
    kappa = rng.choice([0.0, 1.0], n) * rng.uniform(-0.08, 0.08, n)
    cl, cd, cd_open = rng.uniform(-0.3, 2.2, n), rng.uniform(0.01, 0.4, n), rng.uniform(0.01, 0.1, n)
    return v, kappa, cl, cd, cd_open, rng.uniform(-12.0, 12.0, n)


@pytest.mark.slow
@pytest.mark.parametrize("car_index", range(4))
def test_accel_limits_are_the_acceleration_limit_on_every_branch(car_index):
    """Vehicle.accel_limits gives exactly the floats of Vehicle.accel_limit, element by element, and so do the QSS
    passes' node-wise forms of both (qss.node_limits)."""
    from aerorom.simulation.qss import node_limits

    car = branch_cars()[car_index]
    v, kappa, cl, cd, cd_open, head = _random_states(4000, seed=car_index)
    air = v + head
    brake_all = car.accel_limits(v, air, kappa, cl, cd, True)
    accel_all = car.accel_limits(v, air, kappa, cl, cd_open, False)
    lim = node_limits(car, kappa, cl, cd, head, cd_accel=cd_open)
    nodes = np.arange(len(v))
    np.testing.assert_array_equal(lim.brake_all(nodes, v), brake_all)
    np.testing.assert_array_equal(lim.accel_all(nodes, v), accel_all)
    accel_ref = []
    for i in range(len(v)):
        a_i = float(air[i])
        brake = car.accel_limit(float(v[i]), a_i, float(kappa[i]), float(cl[i]), float(cd[i]), True)
        accel = car.accel_limit(float(v[i]), a_i, float(kappa[i]), float(cl[i]), float(cd_open[i]), False)
        accel_ref.append(accel)
        assert lim.brake_at(i, float(v[i])) == brake and brake_all[i] == brake, (i, brake)
        assert lim.accel_at(i, float(v[i])) == accel and accel_all[i] == accel, (i, accel)
    accel_ref = np.array(accel_ref)
    assert np.any(accel_ref < 0) and np.any(accel_ref > 0)  # past the top speed or the grip, and below it


@pytest.mark.slow
@pytest.mark.parametrize("car_index", range(4))
def test_forces_along_and_grip_usages_are_forces_and_grip_usage_on_every_branch(car_index):
    """Vehicle.forces_along gives exactly the floats of Vehicle.forces, field by field and element by element, and
    grip_usages those of grip_usage: driving and braking, within and past the grip, with no grip left at all."""
    car = branch_cars()[car_index]
    v, kappa, cl, cd, _, head = _random_states(3000, seed=10 + car_index)
    rng = np.random.default_rng(car_index)
    a_x = rng.uniform(-60.0, 25.0, len(v))
    fx = rng.uniform(-1.5, 1.5, len(v)) * car.mass * 30.0
    fx[::97] = 0.0
    along = car.forces_along(v, v + head, kappa, cl, cd, a_x)
    usages = car.grip_usages(along, fx)
    seen = set()
    for i in range(len(v)):
        ref = car.forces(float(v[i]), float(v[i] + head[i]), float(kappa[i]), float(cl[i]), float(cd[i]), a_x[i])
        assert tuple(float(x[i]) for x in along) == tuple(ref), i
        usage = car.grip_usage(ref, float(fx[i]))
        assert usages[i] == usage, (i, usages[i], usage)
        seen.add((usage > 1.0, usage == np.inf, ref.usage_front >= 1.0 or ref.usage_rear >= 1.0, fx[i] >= 0))
    assert len(seen) >= 5  # within and past the grip, driving and braking, axles past their lateral limit
