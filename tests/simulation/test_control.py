"""Wing controllers: decisions, actuator rate/position limits, the ROM envelope."""

from __future__ import annotations

import numpy as np
import pytest

from aerorom.config import ConfigError, to_schema
from aerorom.simulation import simulate_lap
from aerorom.simulation import track as T
from aerorom.simulation.control import ControllerConfig, Observation, build_controller
from aerorom.simulation.lap import SimConfig
from aerorom.simulation.vehicle import VehicleConfig, build_vehicle
from tests.helpers.sim import TRACKS_DIR, plant, rom_aero

# its module fixtures are built once: its tests stay on one xdist worker (scripts/test.sh: --dist loadgroup)
pytestmark = pytest.mark.xdist_group("control")


@pytest.fixture(scope="module")
def car():
    return build_vehicle(VehicleConfig())


def _decide(kind, car, s, speed=30.0, position=(15.0, 0.02), dt=10.0, aero=None, **cfg):
    ctl = build_controller(ControllerConfig(kind=kind, **cfg), aero or rom_aero(), car, T.sprint())
    return ctl.decide(Observation(s, speed, speed, *position), dt)


@pytest.mark.slow
def test_objective_wants_downforce_in_corners_and_low_drag_on_straights(car):
    corner = _decide("objective", car, 250.0)  # R 35 m
    straight = _decide("objective", car, 450.0)
    assert (corner.alpha_deg, corner.shape) == (15.0, 0.04)
    aero = rom_aero()
    re = float(car.reynolds(30.0))
    cd_choice = car.wing_coefficients(*aero.coefficients(straight.alpha_deg, straight.shape, re))[1]
    cd_fixed = car.wing_coefficients(*aero.coefficients(15.0, 0.02, re))[1]
    assert straight.alpha_deg < 5.0 and cd_choice < 0.5 * cd_fixed
    assert corner.queries == 9 * 5 and corner.out_of_envelope == 0


@pytest.mark.slow
def test_predictive_moves_before_the_corner_objective_does_not(car):
    before = 185.0  # 15 m before the tight corner, on the slight curve
    pred = _decide("predictive", car, before, speed=25.0, preview_s=0.8)
    obj = _decide("objective", car, before, speed=25.0)
    assert pred.alpha_deg == 15.0 and pred.shape == 0.04
    assert obj.shape < 0.04 or obj.alpha_deg < 15.0


def test_rate_limits_bound_each_step(car):
    d = _decide("objective", car, 450.0, position=(15.0, 0.04), dt=0.02, alpha_rate_deg_s=50.0, camber_rate_per_s=0.1)
    assert d.alpha_deg >= 15.0 - 50.0 * 0.02 - 1e-9
    assert d.shape >= 0.04 - 0.1 * 0.02 - 1e-12


def test_out_of_envelope_reynolds_is_counted(car):
    fast = _decide("objective", car, 450.0, speed=120.0)  # Re = 1.6e6 > ROM range
    assert fast.out_of_envelope == fast.queries > 0


@pytest.mark.slow
def test_ode_trace_respects_actuator_limits(car):
    cfg = dict(alpha_rate_deg_s=40.0, camber_rate_per_s=0.08)
    ctl = build_controller(ControllerConfig(kind="curvature", **cfg), plant(), car)
    r = simulate_lap(T.sprint(), car, ctl, plant(), SimConfig(method="ode"))
    tr = r.trace
    dt = np.diff(tr["t"])
    keep = dt > 1e-6
    assert np.all(np.abs(np.diff(tr["alpha_deg"]))[keep] <= 40.0 * dt[keep] + 1e-6)
    assert np.all(np.abs(np.diff(tr["camber"]))[keep] <= 0.08 * dt[keep] + 1e-9)
    assert tr["alpha_deg"].between(-5 - 1e-9, 15 + 1e-9).all() and tr["camber"].between(-1e-12, 0.04 + 1e-12).all()
    assert tr["alpha_deg"].max() - tr["alpha_deg"].min() > 10  # it did move


def test_drs_uses_two_positions(car):
    ctl = build_controller(ControllerConfig(kind="drs", alpha_rate_deg_s=1000.0, camber_rate_per_s=10.0), plant(), car)
    r = simulate_lap(T.sprint(), car, ctl, plant(), SimConfig(method="qss", control_period_s=0.05))
    settings = set(zip(np.round(r.trace["alpha_deg"], 6), np.round(r.trace["camber"], 6)))
    at_rest = {p for p in settings if p in {(0.0, 0.0), (15.0, 0.02)}}
    assert at_rest == {(0.0, 0.0), (15.0, 0.02)}
    assert len(settings - at_rest) <= 0.1 * len(r.trace)  # only transitions between them


def test_controller_asked_to_leave_the_envelope_is_an_error(car):
    with pytest.raises(
        ValueError, match=r"controller.alpha_max_deg=20.0 is outside the rom model's envelope alpha_deg \[-5, 15\]"
    ):
        build_controller(ControllerConfig(kind="objective", alpha_max_deg=20.0), rom_aero(), car)
    with pytest.raises(ValueError, match="controller.camber_max=0.06"):
        build_controller(ControllerConfig(kind="fixed", camber_max=0.06), plant(), car)


@pytest.mark.parametrize(
    "node,key",
    [
        ({"kind": "bangbang"}, "controller.kind"),
        ({"alpha_deg": 18.0}, "controller.alpha_deg"),
        ({"alpha_rate_deg_s": 0.0}, "controller.alpha_rate_deg_s"),
        ({"w_drag": -1.0}, "controller.w_drag"),
    ],
)
def test_bad_controller_config_names_the_key(node, key):
    with pytest.raises(ConfigError, match=key):
        to_schema(node, ControllerConfig, "controller")


def _curvature(car, aero, **cfg):
    return build_controller(ControllerConfig(kind="curvature", **cfg), aero, car, T.sprint())


def test_curvature_target_cl_is_monotone_in_curvature(car):
    ctl = _curvature(car, plant())
    kappas = np.linspace(0.0, 0.03, 61)
    targets = np.array([ctl.target_cl(k) for k in kappas])
    assert np.all(np.diff(targets) >= 0) and targets[0] == 0.0 and targets[-1] == pytest.approx(1.35)
    assert targets[10] < targets[20]  # strictly rising below kappa_ref


def test_curvature_inverts_the_plant_for_its_target_cl(car):
    """The plant as decider: the angle the controller commands gives the plant's CL = target at the commanded
    camber and the current Re, wherever the target is reachable; otherwise the closest reachable angle."""
    table = plant()
    ctl = _curvature(car, table)
    checked = 0
    for speed in (25.0, 45.0, 70.0):
        re = float(car.reynolds(speed))
        for s in np.linspace(0.0, T.sprint().length, 41):
            d = ctl.decide(Observation(float(s), speed, speed, 5.0, 0.02), 10.0)  # the whole box is reachable
            target = ctl.target_cl(abs(float(T.sprint().curvature(s))))
            cl = float(table.coefficients(d.alpha_deg, d.shape, re)[0])
            grid = table.coefficients(np.linspace(-5, 15, 201), d.shape, re)[0]
            if grid.min() <= target <= grid.max():
                assert cl == pytest.approx(target, abs=2e-3)
                checked += 1
            else:
                assert abs(cl - target) <= np.min(np.abs(grid - target)) + 1e-2
            assert d.queries == ctl.cfg.invert_grid + 1 or d.queries == ctl.cfg.invert_grid
    assert checked > 100


def test_curvature_inversion_respects_the_rate_limited_box(car):
    ctl = _curvature(car, plant())
    d = ctl.decide(Observation(250.0, 30.0, 30.0, -5.0, 0.0), 0.04)  # tight corner, wing flat: only 2.4 deg reachable
    assert d.alpha_deg == pytest.approx(-5.0 + 60.0 * 0.04) and d.shape == pytest.approx(0.12 * 0.04)


@pytest.mark.slow
def test_a_worse_model_gives_the_curvature_controller_a_worse_lap(car):
    """A decider that overestimates CL by 25 % sets a smaller angle for the same target: less downforce in the
    corners, a slower lap; its own belief of the downforce is off by exactly 25 % of the plant's."""
    from aerorom.simulation.sensitivity import DegradedAero

    table = plant()
    track = T.from_csv(TRACKS_DIR / "racelines" / "Spielberg.csv", smoothing_m=0.02)
    sim = SimConfig(method="qss", compare_fixed=False)
    good = simulate_lap(track, car, _curvature(car, table), table, sim).metrics
    worse_aero = DegradedAero(table, cl_bias=0.25)
    worse = simulate_lap(track, car, _curvature(car, worse_aero), table, sim)
    assert worse.metrics["lap_time_s"] > good["lap_time_s"] + 0.02  # 84.52 vs 84.47 s: rear-limited in corners
    tr = worse.trace
    plant_df = 0.5 * car.rho * tr["airspeed"] ** 2 * car.wing_area * tr["cl_wing"]
    assert np.allclose(tr["wing_downforce_believed_n"], 1.25 * plant_df, rtol=1e-9, atol=1e-9)
    assert worse.metrics["belief_downforce_err_max_n"] == pytest.approx(0.25 * plant_df.abs().max(), rel=1e-9)
