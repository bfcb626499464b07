"""A flapped rear wing (the S1223, issue 26): alpha and the flap as two actuators, the section's XFOIL table as the
plant, the flap's own limits, DRS on the flap, the oracle's bound, and the errors that name what is wrong.

Real inputs: the committed section dataset's XFOIL table and the real configs (conf/wing/s1223.yaml)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest

from aerorom.apps import compose
from aerorom.config import ConfigError, to_schema
from aerorom.simulation import simulate_lap
from aerorom.simulation import track as T
from aerorom.simulation.aero import PhysicsAero
from aerorom.simulation.control import ControllerConfig, Observation, build_controller
from aerorom.simulation.lap import SimConfig
from aerorom.simulation.vehicle import VehicleConfig, build_vehicle
from tests.helpers.sim import SECTION_CSV, section_plant, wing_plant

# the section table is fitted once per process: these tests stay on one xdist worker
pytestmark = pytest.mark.xdist_group("flap")


def s1223(kind: str, **overrides) -> ControllerConfig:
    """The ``kind`` controller with the S1223 wing's settings and limits, as conf/wing/s1223.yaml gives them."""
    cfg = to_schema(compose("wing=s1223", f"controller={kind}").controller, ControllerConfig, "controller")
    return dataclasses.replace(cfg, **overrides)


@pytest.fixture(scope="module")
def car():
    """The default car (its body's areas given, so the wing's reference setting does not enter)."""
    return build_vehicle(VehicleConfig())


def test_flapped_table_passes_through_every_xfoil_point_at_its_nodes():
    table = section_plant()
    assert table.envelope == {"alpha_deg": (-8.0, 20.0), "flap_deg": (-10.0, 25.0), "re": (1.5e5, 2e6)}
    df = pd.read_csv(SECTION_CSV)
    df = df[~df["outlier"]]
    cl, cd = table.coefficients(df["alpha_deg"], df["flap_deg"], df["re"])
    assert np.allclose(cl, df["cl"], rtol=0, atol=1e-9) and np.allclose(cd, df["cd"], rtol=0, atol=1e-9)
    # the float path (the ODE's) and the grid path (the controllers') answer what the array path does
    row = df.iloc[len(df) // 2]
    assert table.point(row["alpha_deg"], row["flap_deg"], row["re"]) == pytest.approx((row["cl"], row["cd"]))
    alphas, flaps = np.array([2.0, 5.0, 9.5]), np.array([-10.0, 7.5, 25.0])
    grid_cl, grid_cd = table.coefficients_grid(alphas, flaps, 6e5)
    a, f = np.meshgrid(alphas, flaps, indexing="ij")
    cl_ref, cd_ref = table.coefficients(a, f, np.full(a.shape, 6e5))
    assert np.allclose(grid_cl, cl_ref, atol=1e-12) and np.allclose(grid_cd, cd_ref, atol=1e-12)
    # between two flap nodes (10 and 12.5 deg) the lift lies between theirs: more flap, more lift
    lo, mid, hi = (table.coefficients(5.0, f, 6.16e5)[0] for f in (10.0, 11.25, 12.5))
    assert lo < mid < hi


def test_physics_decider_of_a_flapped_table_needs_the_hinge():
    frame = pd.read_csv(SECTION_CSV)
    with pytest.raises(ValueError, match="needs aero.hinge_x"):
        PhysicsAero.fit(frame)
    physics = PhysicsAero.fit(frame, hinge_x=0.75)
    assert set(physics.envelope) == {"alpha_deg", "flap_deg", "re"}
    cl0, _ = physics.coefficients(4.0, 0.0, 6e5)
    cl10, _ = physics.coefficients(4.0, 10.0, 6e5)
    assert 0.2 < float(cl10 - cl0) < 1.0  # thin-airfoil flap theory: ~0.6 * 2 pi * 10 deg, times the fitted eta


def test_the_flap_moves_at_its_own_rate_independently_of_alpha(car):
    """A step of both actuators (alpha 2 -> 5 deg, flap -10 -> 10 deg): each takes |step| / its rate, alpha 0.05 s at
    60 deg/s, the flap 0.2 s at 100 deg/s."""
    ctl = build_controller(s1223("fixed"), section_plant(), car, T.sprint())
    dt, alpha, flap = 0.01, 2.0, -10.0
    reached = {}
    for k in range(1, 40):
        d = ctl.decide(Observation(0.0, 30.0, 30.0, alpha, flap), dt)
        assert abs(d.alpha_deg - alpha) <= 60.0 * dt + 1e-12 and abs(d.shape - flap) <= 100.0 * dt + 1e-12
        alpha, flap = d.alpha_deg, d.shape
        if alpha == 5.0:
            reached.setdefault("alpha", k * dt)
        if flap == 10.0:
            reached.setdefault("flap", k * dt)
    assert reached["alpha"] == pytest.approx(3.0 / 60.0) and reached["flap"] == pytest.approx(20.0 / 100.0)


def test_ode_trace_holds_each_actuator_to_its_own_rate(car):
    """On the ODE the DRS's flap swings -10 <-> 10 deg at its 100 deg/s, faster than alpha could move (60)."""
    cfg = s1223("drs", drs_alpha_deg=2.0)  # alpha moves too (5 <-> 2 deg), so both limits are exercised at once
    ctl = build_controller(cfg, section_plant(), car)
    tr = simulate_lap(T.sprint(), car, ctl, section_plant(), SimConfig(method="ode", compare_fixed=False)).trace
    dt = np.diff(tr["t"])
    keep = dt > 1e-6
    flap_rate = np.abs(np.diff(tr["flap_deg"]))[keep] / dt[keep]
    alpha_rate = np.abs(np.diff(tr["alpha_deg"]))[keep] / dt[keep]
    assert flap_rate.max() <= 100.0 + 1e-6 and alpha_rate.max() <= 60.0 + 1e-6
    assert flap_rate.max() > 99.0 and alpha_rate.max() > 59.0  # both at their own limit, not at one shared rate
    assert "camber" not in tr.columns and tr["flap_deg"].between(-10.0, 25.0).all()


def test_drs_opens_the_flap_to_its_low_drag_stop_in_the_zones(car):
    cfg = s1223("drs", flap_rate_deg_s=2000.0)  # fast enough that the trace sits at the two settings
    track = T.sprint()
    ctl = build_controller(cfg, section_plant(), car, track)
    r = simulate_lap(track, car, ctl, section_plant(), SimConfig(method="qss", control_period_s=0.02))
    tr = r.trace
    assert r.shape == "flap_deg" and (tr["alpha_deg"] == cfg.alpha_deg).all()  # alpha stays where it is
    zone = np.array([track.max_abs_curvature_ahead(s, cfg.drs_lookahead_m) < cfg.drs_kappa_open for s in tr["s"]])
    at_rest = np.isin(tr["flap_deg"], [cfg.drs_flap_deg, cfg.flap_deg])
    assert at_rest.mean() > 0.95  # only the short transitions lie between them
    open_ = tr["flap_deg"] == cfg.drs_flap_deg
    assert cfg.drs_flap_deg == -10.0 and 0.2 < zone.mean() < 0.9
    assert (open_[at_rest] == zone[at_rest]).mean() > 0.97  # open in the zones, closed (flap 10 deg) elsewhere


def test_oracle_is_never_slower_than_any_controller_with_the_flapped_wing(car):
    track, table = T.sprint(), section_plant()
    sim = SimConfig(method="qss")
    oracle = simulate_lap(track, car, build_controller(s1223("oracle"), table, car), table, sim)
    laps = {
        kind: simulate_lap(track, car, build_controller(s1223(kind), table, car), table, sim).metrics["lap_time_s"]
        for kind in ("fixed", "drs", "objective", "predictive")
    }
    best = oracle.metrics["lap_time_s"]
    assert all(best <= lap + 1e-6 for lap in laps.values()), (best, laps)
    assert best < laps["fixed"] - 0.02 and laps["drs"] < laps["fixed"]  # 16.484 s against 16.509 (drs 16.497)
    cfg = s1223("oracle")
    assert oracle.trace["flap_deg"].between(cfg.flap_min_deg, cfg.flap_max_deg).all()
    assert oracle.trace["alpha_deg"].between(cfg.alpha_min_deg, cfg.alpha_max_deg).all()


@pytest.mark.parametrize(
    "node,key",
    [
        ({"flap_deg": 30.0}, "controller.flap_deg=30.0 is outside the actuator limits"),
        ({"drs_flap_deg": -12.0}, "controller.drs_flap_deg"),
        ({"flap_min_deg": 30.0}, "controller.flap_min_deg=30.0 must be < flap_max_deg"),
        ({"flap_rate_deg_s": 0.0}, "controller.flap_rate_deg_s must be a finite number > 0"),
        ({"flap_rate_deg_s": math.inf}, "controller.flap_rate_deg_s"),
        ({"grid_flap": 1}, "controller.grid_flap"),
    ],
)
def test_a_bad_flap_config_value_names_its_key(node, key):
    with pytest.raises(ConfigError, match=key):
        to_schema(node, ControllerConfig, "controller")


def test_flap_limits_outside_the_section_model_name_their_key(car):
    with pytest.raises(ValueError, match=r"controller.flap_max_deg=30.0 is outside the xfoil_table model's envelope "):
        build_controller(s1223("objective", flap_max_deg=30.0), section_plant(), car)
    with pytest.raises(ConfigError, match="vehicle.reference_flap_deg"):
        to_schema({"reference_flap_deg": math.nan}, VehicleConfig, "vehicle")


def test_plant_and_decider_of_different_sections_is_a_one_line_error(car):
    """A NACA-family model (by camber) cannot decide for the flapped wing, nor the reverse."""
    naca, flapped = wing_plant(), section_plant()
    for plant, decider in ((flapped, naca), (naca, flapped)):
        ctl = build_controller(ControllerConfig(kind="fixed"), decider, car)
        with pytest.raises(ValueError, match=r"the plant \(xfoil_table\) sets the wing by \w+ but the decider") as err:
            simulate_lap(T.sprint(), car, ctl, plant, SimConfig(method="qss"))
        assert "\n" not in str(err.value)


def test_the_s1223_car_has_the_f1_cars_areas_at_its_fixed_setting():
    """vehicle=f1 wing=s1223: at the reference setting (the S1223's fixed one) the whole car's drag and lift areas
    are vehicle=f1's (TUM's), so the fixed-wing S1223 laps stay comparable with the NACA car's."""
    cfg = to_schema(compose("vehicle=f1", "wing=s1223").vehicle, VehicleConfig, "vehicle")
    car, table = build_vehicle(cfg, section_plant()), section_plant()
    fixed = s1223("fixed")
    assert (cfg.reference_alpha_deg, cfg.reference_flap_deg) == (fixed.alpha_deg, fixed.flap_deg)
    cl2, cd2 = table.point(fixed.alpha_deg, fixed.flap_deg, float(car.reynolds(cfg.reference_speed_mps)))
    cl3, cd3 = car.wing_point(cl2, cd2)
    assert car.body_cla + car.wing_area * cl3 == pytest.approx(cfg.total_cla_m2, rel=1e-12)
    assert car.body_cda + car.wing_area * cd3 == pytest.approx(cfg.total_cda_m2, rel=1e-12)
    assert car.cla_front == cfg.front_cla_m2 and car.cla_rear_body > 0
