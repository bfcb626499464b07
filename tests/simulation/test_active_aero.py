"""The 2026 car (issue 27): a flapped front and rear wing, the aero balance, the two-mode rule's zones and
transitions, the predictive controller's balance band and the oracle's bound, in closed form where one exists.

Real inputs: the committed section dataset's XFOIL table (the S1223 with its flap) as the plant of both wings, and
the real configs (conf/vehicle/f1_2026.yaml, conf/wing/s1223.yaml, conf/controller/two_mode.yaml)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from aerorom.apps import compose
from aerorom.config import ConfigError, to_schema
from aerorom.simulation import simulate_lap
from aerorom.simulation import track as T
from aerorom.simulation.control import ControllerConfig, Observation, build_controller, straight_zones
from aerorom.simulation.lap import SimConfig
from aerorom.simulation.qss import front_coefficients_at, wing_coefficients_at
from aerorom.simulation.vehicle import VehicleConfig, build_vehicle
from tests.helpers.sim import section_plant, wing_plant

# the section table is fitted once per process: these tests stay on one xdist worker with the flap tests
pytestmark = pytest.mark.xdist_group("flap")

HAIRPIN_R = 30.0  # m: the synthetic track's two hairpins (half circles) and the straight between them
STRAIGHT = (math.pi * HAIRPIN_R, math.pi * HAIRPIN_R + 600.0)
QSS = SimConfig(method="qss")


def hairpins_track() -> T.Track:
    """Open: a hairpin, 600 m of straight, a hairpin, 100 m to the line."""
    half = math.pi * HAIRPIN_R

    def kappa(s):
        s = np.asarray(s, dtype=float)
        return np.where((s < half) | ((s >= STRAIGHT[1]) & (s < STRAIGHT[1] + half)), 1.0 / HAIRPIN_R, 0.0)

    return T.from_curvature("hairpins", kappa, STRAIGHT[1] + half + 100.0)


def cfg_2026(kind: str, **overrides) -> ControllerConfig:
    """The ``kind`` controller with the 2026 car's settings (conf/wing/s1223.yaml and the controller's file)."""
    cfg = to_schema(compose("wing=s1223", f"controller={kind}").controller, ControllerConfig, "controller")
    return dataclasses.replace(cfg, **overrides)


@pytest.fixture(scope="module")
def car():
    """vehicle=f1_2026 with wing=s1223, the section's table the plant of both wings."""
    groups = compose("experiment=aa2026_fixed")
    return build_vehicle(to_schema(groups.vehicle, VehicleConfig, "vehicle"), section_plant())


@pytest.fixture(scope="module")
def track():
    return hairpins_track()


@pytest.fixture(scope="module")
def laps(car, track):
    """One lap per strategy on the hairpins track, every decider the plant's table."""
    plant = section_plant()
    out = {}
    for name, kind, extra in (
        ("fixed", "fixed", {}),
        ("drs", "drs", {}),
        ("two_mode", "two_mode", {}),
        ("partial", "two_mode", {"partial": True}),
        ("predictive", "predictive", {}),
        ("oracle", "oracle", {}),
    ):
        ctl = build_controller(cfg_2026(kind, **extra), plant, car, track)
        out[name] = simulate_lap(track, car, ctl, plant, QSS)
    return out


def corner_mode(car, air):
    """Both wings' plant 3D coefficients at Corner Mode (alpha 5 deg, flaps 10 deg) at these airspeeds [m/s]."""
    air = np.atleast_1d(np.asarray(air, dtype=float))
    rear = wing_coefficients_at(car, section_plant(), np.full(air.shape, 5.0), np.full(air.shape, 10.0), air)
    front = front_coefficients_at(car, section_plant(), np.full(air.shape, 10.0), air)
    return rear, front


def test_the_2026_car_at_corner_mode_has_f1s_drag_downforce_and_front_share(car):
    """At the reference speed with both wings at Corner Mode: CdA 1.56, ClA 4.88, front ClA 2.20 m^2 (vehicle=f1)."""
    (cl, cd), (clf, cdf) = corner_mode(car, 55.0)
    f = car.forces_along(55.0, 55.0, 0.0, cl, cd, cl_front=clf, cd_front=cdf)
    q = 0.5 * car.rho * 55.0**2
    assert float(f.drag[0]) / q == pytest.approx(1.56, abs=1e-12)
    assert float(f.downforce[0]) / q == pytest.approx(4.88, abs=1e-12)
    assert float(f.downforce_front[0]) / q == pytest.approx(2.20, abs=1e-12)
    assert car.front_wing_area == 0.9 and 0.0 < car.cla_front < 2.20  # the front wing makes part of the 2.20


def test_moving_one_wing_shifts_the_balance_by_its_share_of_the_downforce(car):
    """Balance b = F / T (front axle's lift area over the car's). One wing's lift area changed by d moves it to
    (F + d) / (T + d) for the front wing and F / (T + d) for the rear: the forces and vehicle.balance agree."""
    (cl, _), (clf, _) = corner_mode(car, 60.0)
    front = car.cla_front + car.front_wing_area * clf[0]
    total = front + car.cla_rear_body + car.wing_area * cl[0]
    for d_front, d_rear in ((-0.3, 0.0), (0.0, -0.3), (0.2, 0.0), (0.0, 0.25)):
        expected = 100.0 * (front + d_front) / (total + d_front + d_rear)
        clf_new, cl_new = clf[0] + d_front / car.front_wing_area, cl[0] + d_rear / car.wing_area
        assert float(car.balance(clf_new, cl_new)) == pytest.approx(expected, rel=1e-13)
        f = car.forces_along(60.0, 60.0, 0.0, cl_new, 0.03, cl_front=clf_new, cd_front=0.03)
        assert 100.0 * float(f.downforce_front) / float(f.downforce) == pytest.approx(expected, rel=1e-13)
    # closing the rear flap alone moves the balance forward, the front alone backward
    assert (
        float(car.balance(clf[0], cl[0] - 0.2))
        > float(car.balance(clf[0], cl[0]))
        > float(car.balance(clf[0] - 0.2, cl[0]))
    )


def test_the_zone_rule_finds_exactly_the_straight_between_two_hairpins(car, track, laps):
    """From the Corner Mode lap: one zone, from the first hairpin's exit to the braking point for the second."""
    fixed = laps["fixed"].trace
    s, v, kappa = fixed["s"].to_numpy(), fixed["v"].to_numpy(), fixed["kappa"].to_numpy()
    zones = straight_zones(s, v, kappa, ay_max=10.0, min_length=250.0, closed=False)
    assert len(zones) == 1
    start, length = zones[0]
    exit_node = s[np.argmax(s >= STRAIGHT[0])]  # the first node on the straight
    braking = s[np.flatnonzero((s > STRAIGHT[0]) & (np.append(np.diff(v), 0.0) < 0))[0]]
    assert start == pytest.approx(exit_node, abs=1e-9)
    assert start + length == pytest.approx(braking, abs=1e-9)
    assert STRAIGHT[0] <= start < start + length <= STRAIGHT[1]
    # the two_mode lap's zone column is that zone, ending at its own braking point (never after Corner Mode's)
    inside = laps["two_mode"].trace
    first, last = inside.loc[inside["zone"] == 1.0, "s"].agg(["min", "max"]).tolist()
    assert first == pytest.approx(start) and braking - 20.0 < last <= braking
    # a threshold above the hairpins' lateral acceleration takes them in too; a longer minimum finds none
    assert straight_zones(s, v, kappa, 1e3, 250.0, False)[0][1] > length
    assert straight_zones(s, v, kappa, 10.0, length + 1.0, False) == []


def test_straight_mode_saves_exactly_the_drag_of_both_wings_delta_cd_times_q_times_area(car, laps):
    """Where both flaps are open (two_mode in its zone), the car's drag is Corner Mode's at the same airspeed minus
    q (A_rear dCD_rear + A_front dCD_front), dCD from the plant at each wing's Reynolds number."""
    trace = laps["two_mode"].trace
    open_ = trace[(trace["flap_deg"] == -10.0) & (trace["front_flap_deg"] == -10.0)]
    assert len(open_) > 50
    air = open_["airspeed"].to_numpy()
    q = 0.5 * car.rho * air * np.abs(air)
    (_, cd_r), (_, cd_f) = corner_mode(car, air)
    d_cd_r, d_cd_f = cd_r - open_["cd_wing"].to_numpy(), cd_f - open_["cd_front_wing"].to_numpy()
    assert np.all(d_cd_r > 0.005) and np.all(d_cd_f > 0.005)
    drag_corner = q * (car.body_cda + car.wing_area * cd_r + car.front_wing_area * cd_f)
    saved = drag_corner - open_["drag_n"].to_numpy()
    assert saved == pytest.approx(q * (car.wing_area * d_cd_r + car.front_wing_area * d_cd_f), rel=1e-12)


def test_two_mode_transitions_take_transition_s_and_the_flaps_are_closed_at_the_braking_point(car, track, laps):
    ctl = build_controller(cfg_2026("two_mode"), section_plant(), car, track)
    fixed = laps["fixed"].trace
    ctl.plan(fixed["s"].to_numpy(), fixed["v"].to_numpy(), fixed["kappa"].to_numpy(), False, True)
    start, length = ctl.zones[0]
    # opening in the zone: each flap at 20 deg / 0.4 s = 50 deg/s, so open after 0.4 s and not before
    rear, front, dt = 10.0, 10.0, 0.04
    for step in range(10):
        d = ctl.decide(Observation(start + 1.0, 50.0, 50.0, 5.0, rear, front), dt)
        rear, front = d.shape, d.front_flap_deg
        assert (rear, front) == pytest.approx((10.0 - 50.0 * dt * (step + 1),) * 2)
    assert (rear, front) == pytest.approx((-10.0, -10.0))
    # closer to the zone's end than 0.4 s at this speed: closing (partial: the rear never moves)
    d = ctl.decide(Observation(start + length - 0.39 * 80.0, 80.0, 80.0, 5.0, -10.0, -10.0), dt)
    assert (d.shape, d.front_flap_deg) == pytest.approx((-8.0, -8.0))
    trace = laps["two_mode"].trace
    brake = trace.index[trace["s"] >= start + length][0]
    assert trace.loc[brake, ["flap_deg", "front_flap_deg"]].tolist() == pytest.approx([10.0, 10.0])
    partial = laps["partial"].trace
    assert np.all(partial["flap_deg"] == 10.0) and partial["front_flap_deg"].min() == pytest.approx(-10.0)


def test_two_mode_zones_are_the_laps_own_and_closing_the_flaps_is_not_a_braking_point(car, track, laps):
    """A lap's first plan finds the zones afresh (a controller driven before, on another profile, keeps none of
    its zones), and a later plan ends a zone only where the car brakes: the ~1 m/s^2 the flaps' closing costs at
    top speed does not shorten it."""
    ctl = build_controller(cfg_2026("two_mode"), section_plant(), car, track)
    fixed = laps["fixed"].trace
    s, v, kappa = (fixed[k].to_numpy() for k in ("s", "v", "kappa"))
    ctl.plan(s, v * 0.9, kappa, False, True)  # another profile first
    ctl.plan(s, v, kappa, False, True)
    assert ctl.zones == straight_zones(s, v, kappa, 10.0, 250.0, False)
    start, length = ctl.zones[0]
    slowed = v.copy()
    late = (s > start + length - 60.0) & (s < start + length)
    slowed[late] -= 0.5 * np.cumsum(late)[late] / late.sum()  # 0.5 m/s lost over the zone's last 60 m
    ctl.plan(s, slowed, kappa, False, False)
    assert ctl.zones == [(start, length)]


def test_partial_two_mode_needs_only_the_front_flaps_rate(car, track):
    plant = section_plant()
    build_controller(cfg_2026("two_mode", partial=True, flap_rate_deg_s=10.0), plant, car, track)  # rear never moves
    with pytest.raises(ValueError, match="needs 50 deg/s, faster than flap_rate_deg_s=10"):
        build_controller(cfg_2026("two_mode", flap_rate_deg_s=10.0), plant, car, track)


def test_predictive_and_oracle_keep_the_balance_inside_its_band_and_two_mode_leaves_it(laps):
    band = cfg_2026("predictive").balance_band_pct
    for name in ("predictive", "oracle"):
        assert laps[name].metrics["aero_balance_shift_max_pct"] <= band + 1e-12
    # both flaps fully open take the balance further than the band: the rule's cost the others avoid
    assert laps["two_mode"].metrics["aero_balance_shift_max_pct"] > band
    assert laps["fixed"].metrics["aero_balance_shift_max_pct"] == pytest.approx(0.0, abs=1e-12)


def test_the_oracle_is_never_slower_than_any_controller_and_every_active_one_beats_fixed(laps):
    oracle = laps["oracle"].metrics["lap_time_s"]
    for name, lap in laps.items():
        assert oracle <= lap.metrics["lap_time_s"] + 1e-9, name
    fixed = laps["fixed"].metrics["lap_time_s"]
    for name in ("drs", "two_mode", "predictive"):
        assert laps[name].metrics["lap_time_s"] < fixed
        assert laps[name].metrics["energy_drag_kj"] < laps["fixed"].metrics["energy_drag_kj"]


def test_2026_errors_name_what_is_wrong(car, track):
    plant = section_plant()
    with pytest.raises(ValueError, match="needs a car with a front wing"):
        build_controller(cfg_2026("two_mode"), plant, build_vehicle(VehicleConfig()), track)
    with pytest.raises(ValueError, match="transition_s=0.1 needs 200 deg/s, faster than flap_rate_deg_s=100"):
        build_controller(cfg_2026("two_mode", transition_s=0.1), plant, car, track)
    with pytest.raises(ValueError, match="front_flap_max_deg=30"):
        build_controller(cfg_2026("predictive", front_flap_max_deg=30.0), plant, car, track)
    with pytest.raises(ValueError, match="its laps are quasi-steady"):
        simulate_lap(track, car, build_controller(cfg_2026("fixed"), plant, car, track), plant, SimConfig())
    with pytest.raises(ValueError, match="controller.balance_band_pct must be >= 0"):
        cfg_2026("predictive", balance_band_pct=-1.0)
    with pytest.raises(ConfigError, match="vehicle.front_wing.chord_m must be a finite number > 0"):
        to_schema(compose("experiment=aa2026_fixed", "vehicle.front_wing.chord_m=0").vehicle, VehicleConfig, "vehicle")
    groups = compose("experiment=aa2026_fixed")
    with pytest.raises(ValueError, match="its plant must be a flapped section's table"):
        build_vehicle(to_schema(groups.vehicle, VehicleConfig, "vehicle"), wing_plant())
