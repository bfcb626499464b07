"""Lap dynamics: closed-form steady states, energy balance, ODE vs QSS, wind, and the effect of the wing.

Solver limits (no power, grip usage, energy from nowhere): tests/simulation/test_robustness.py."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from aerorom.apps import vehicle_from_conf
from aerorom.simulation import METRIC_KEYS, simulate_lap
from aerorom.simulation import track as T
from aerorom.simulation.control import ControllerConfig, build_controller
from aerorom.simulation.lap import SimConfig
from aerorom.simulation.wind import WindConfig
from tests.helpers.sim import GRIP_TOLERANCE, TRACKS_DIR, branch_cars, controller, plant, vehicle


def wing_at(car, v, alpha=15.0, camber=0.02):
    cl2, cd2 = plant().coefficients(alpha, camber, float(car.reynolds(v)))
    return car.wing_coefficients(cl2, cd2)


def test_metrics_have_the_contract_keys():
    car = vehicle()
    result = simulate_lap(T.sprint(), car, controller("objective", car), plant(), SimConfig(method="qss"))
    assert set(METRIC_KEYS) <= set(result.metrics)
    for col in ("s", "t", "v", "alpha_deg", "camber", "downforce_n", "drag_n", "ax", "ay"):
        assert col in result.trace.columns
    assert result.trace["s"].is_monotonic_increasing and result.trace["t"].is_monotonic_increasing


@pytest.mark.slow
@pytest.mark.parametrize("method", ["qss", "ode"])
def test_steady_speed_on_a_circle_with_downforce(method):
    """The default car is rear-limited: v^2 = mu W_r / (share_r m kappa - mu rho/2 (ClA_r,body + A CL_wing(v)))
    (constant mu; no load transfer), with the wing's CL at the Reynolds number of that speed."""
    car = vehicle(mu_load_sensitivity=0.0)
    R, mu, m, g = 70.0, car.mu[3], car.mass, car.g

    def closed_form(v):
        cl3, _ = wing_at(car, v)
        k = 0.5 * car.rho * (car.cla_rear_body + car.wing_area * float(cl3))
        return math.sqrt(mu * m * g * car.share_rear / (car.share_rear * m / R - mu * k))

    expected = brentq(lambda v: closed_form(v) - v, 5.0, 80.0)
    front = math.sqrt(
        car.mu[1] * m * g * car.share_front / (car.share_front * m / R - car.mu[1] * 0.5 * car.rho * car.cla_front)
    )
    assert expected < front  # the rear axle is the one that slides
    result = simulate_lap(T.circle(R), car, controller("fixed", car), plant(), SimConfig(method=method))
    v = result.trace["v"].to_numpy()
    assert np.median(v) == pytest.approx(expected, rel=5e-3)
    assert result.metrics["lap_time_s"] == pytest.approx(2 * math.pi * R / expected, rel=5e-3)
    assert result.metrics["grip_usage_max"] <= 1.0 + GRIP_TOLERANCE


@pytest.mark.slow
@pytest.mark.parametrize("method", ["qss", "ode"])
def test_terminal_speed_from_power_and_drag(method):
    car = vehicle(power_w=120e3)
    eta_p = car.cfg.drivetrain_efficiency * car.cfg.power_w

    def surplus(v):
        cl3, cd3 = wing_at(car, v)
        q = 0.5 * car.rho * v * v
        drag = q * (car.body_cda + car.wing_area * float(cd3))
        rolling = car.cfg.rolling_resistance * (car.mass * car.g + q * (car.body_cla + car.wing_area * float(cl3)))
        return eta_p / v - drag - rolling

    v_term = brentq(surplus, 10.0, 150.0)
    straight = T.from_curvature("straight", lambda s: 0.0 * s, 4000.0)
    result = simulate_lap(
        straight, car, controller("fixed", car), plant(), SimConfig(method=method, start_speed_mps=0.97 * v_term)
    )
    assert result.trace["v"].iloc[-1] == pytest.approx(v_term, rel=5e-3)
    assert result.metrics["v_max_kmh"] / 3.6 <= v_term * (1 + 1e-3)


@pytest.mark.slow
def test_coast_down_matches_closed_form():
    """No power, no wing: dv/dt = -(A + B v^2) -> v(t) = sqrt(A/B) tan(atan(v0 sqrt(B/A)) - sqrt(AB) t)."""
    car = vehicle(power_w=0.0, has_wing=False)
    crr = car.cfg.rolling_resistance
    A = crr * car.g
    B = 0.5 * car.rho * (car.body_cda + crr * car.body_cla) / car.mass
    v0 = 50.0
    straight = T.from_curvature("straight", lambda s: 0.0 * s, 1000.0)
    result = simulate_lap(straight, car, controller("fixed", car), plant(), SimConfig(method="ode", start_speed_mps=v0))
    t, v = result.trace["t"].to_numpy(), result.trace["v"].to_numpy()
    expected = math.sqrt(A / B) * np.tan(np.arctan(v0 * math.sqrt(B / A)) - math.sqrt(A * B) * t)
    assert np.max(np.abs(v - expected) / expected) < 2e-3
    assert result.metrics["energy_braking_kj"] < 1e-3 * result.metrics["energy_drag_kj"]
    assert result.metrics["energy_propulsive_kj"] == 0.0


@pytest.mark.slow
def test_energy_balance_ode_active_wing():
    """Propulsive work = kinetic energy change + drag + rolling + braking, within 0.5 %."""
    car = vehicle()
    r = simulate_lap(T.sprint(), car, controller("predictive", car), plant(), SimConfig(method="ode"))
    m = r.metrics
    dke = 0.5 * car.mass * (r.trace["v"].iloc[-1] ** 2 - r.trace["v"].iloc[0] ** 2) / 1e3
    lhs = m["energy_propulsive_kj"]
    rhs = dke + m["energy_drag_kj"] + m["energy_rolling_kj"] + m["energy_braking_kj"]
    assert lhs == pytest.approx(rhs, rel=5e-3)
    assert 0 < m["energy_wing_drag_kj"] < m["energy_drag_kj"]
    assert m["grip_usage_max"] <= 1.0 + GRIP_TOLERANCE  # the driver never asks more than the tyres have


@pytest.mark.slow
@pytest.mark.parametrize("track_name", ["sprint", "Spielberg"])
def test_ode_and_qss_agree_within_one_percent_fixed_wing(track_name):
    if track_name == "sprint":
        track, car = T.sprint(), vehicle()
    else:
        track, car = T.from_csv(TRACKS_DIR / "racelines" / f"{track_name}.csv"), vehicle("f1")
    ctl = controller("fixed", car)
    ode = simulate_lap(track, car, ctl, plant(), SimConfig(method="ode"))
    qss = simulate_lap(track, car, ctl, plant(), SimConfig(method="qss"))
    assert ode.metrics["lap_time_s"] == pytest.approx(qss.metrics["lap_time_s"], rel=0.01)
    assert ode.metrics["energy_drag_kj"] == pytest.approx(qss.metrics["energy_drag_kj"], rel=0.02)
    assert ode.metrics["lateral_offset_max_m"] < 0.5  # the driver keeps the car on its line
    assert ode.metrics["grip_usage_max"] <= 1.0 + GRIP_TOLERANCE
    if track.closed:  # flying lap: exit speed = entry speed
        assert ode.metrics["v_exit_kmh"] == pytest.approx(ode.metrics["v_entry_kmh"], rel=0.01)


@pytest.mark.slow
def test_wing_settings_change_corner_and_straight_speeds():
    """More rear downforce -> faster corners on the rear-limited default car (the wing moves its balance); less drag
    -> faster straights; active wings beat the fixed one (F1 car, real circuit, QSS)."""
    track = T.from_csv(TRACKS_DIR / "racelines" / "Spielberg.csv", smoothing_m=0.02)
    gt = vehicle()
    gt_high = simulate_lap(
        track, gt, controller("fixed", gt, alpha_deg=15.0, camber=0.04), plant(), SimConfig(method="qss")
    )
    gt_low = simulate_lap(
        track, gt, controller("fixed", gt, alpha_deg=0.0, camber=0.0), plant(), SimConfig(method="qss")
    )
    corner_speed = lambda r: r.trace["v"][r.trace["kappa"].abs() > 0.005].mean() * 3.6
    assert corner_speed(gt_high) > corner_speed(gt_low) + 2.0
    assert gt_high.metrics["v_min_kmh"] > gt_low.metrics["v_min_kmh"] + 0.3  # the slowest corner: ~18 m/s, little aero
    assert gt_low.metrics["v_max_kmh"] > gt_high.metrics["v_max_kmh"] + 2.0
    car = vehicle("f1")
    high = simulate_lap(
        track, car, controller("fixed", car, alpha_deg=15.0, camber=0.04), plant(), SimConfig(method="qss")
    )
    low = simulate_lap(
        track, car, controller("fixed", car, alpha_deg=0.0, camber=0.0), plant(), SimConfig(method="qss")
    )
    # TUM's F1 car is front-limited: its rear wing does not change the slowest steady corner, only the straights
    assert high.metrics["v_min_kmh"] == pytest.approx(low.metrics["v_min_kmh"], abs=0.5)
    assert low.metrics["v_max_kmh"] > high.metrics["v_max_kmh"] + 3.0
    base = simulate_lap(track, car, controller("fixed", car), plant(), SimConfig(method="qss"))
    drs = simulate_lap(track, car, controller("drs", car), plant(), SimConfig(method="qss"))
    pred = simulate_lap(track, car, controller("predictive", car), plant(), SimConfig(method="qss"))
    assert drs.metrics["lap_time_s"] < base.metrics["lap_time_s"] - 0.1
    assert pred.metrics["lap_time_s"] < base.metrics["lap_time_s"] - 0.1
    assert pred.metrics["energy_drag_kj"] < base.metrics["energy_drag_kj"]


@pytest.mark.slow
def test_wind_is_seeded():
    car = vehicle()
    ctl = controller("objective", car)
    wind = WindConfig(enabled=True, speed_mps=4.0, gust_mps=1.5)
    a = simulate_lap(T.sprint(), car, ctl, plant(), SimConfig(method="qss", wind=wind), seed=1)
    b = simulate_lap(T.sprint(), car, ctl, plant(), SimConfig(method="qss", wind=wind), seed=1)
    c = simulate_lap(T.sprint(), car, ctl, plant(), SimConfig(method="qss", wind=wind), seed=2)
    calm = simulate_lap(T.sprint(), car, ctl, plant(), SimConfig(method="qss"), seed=1)
    assert a.metrics["lap_time_s"] == b.metrics["lap_time_s"]
    assert a.metrics["lap_time_s"] != c.metrics["lap_time_s"]
    assert np.any(a.trace["airspeed"] != a.trace["v"]) and np.all(calm.trace["airspeed"] == calm.trace["v"])


@pytest.mark.slow
def test_same_inputs_same_ode_lap():
    car = vehicle()
    ctl = controller("curvature", car)
    a = simulate_lap(T.sprint(), car, ctl, plant(), SimConfig(method="ode"))
    b = simulate_lap(T.sprint(), car, ctl, plant(), SimConfig(method="ode"))
    assert a.metrics["lap_time_s"] == b.metrics["lap_time_s"]
    assert a.trace["v"].equals(b.trace["v"])


@pytest.mark.slow
@pytest.mark.parametrize("case", ["sprint", "Spielberg"])
def test_oracle_is_never_slower_than_any_controller(case):
    """The oracle takes at every node the best setting within the actuator's limits for the phase: no controller
    (all of them rate-limited, with the same position limits) can beat it on the QSS solver."""
    if case == "sprint":
        track, car = T.sprint(), vehicle()
    else:
        track, car = T.from_csv(TRACKS_DIR / "racelines" / f"{case}.csv", smoothing_m=0.02), vehicle("f1")
    sim = SimConfig(method="qss")
    oracle = simulate_lap(track, car, controller("oracle", car), plant(), sim)
    laps = {
        kind: simulate_lap(track, car, controller(kind, car), plant(), sim).metrics["lap_time_s"]
        for kind in ("fixed", "drs", "curvature", "objective", "predictive")
    }
    best = oracle.metrics["lap_time_s"]
    assert all(best <= lap + 1e-6 for lap in laps.values()), (best, laps)
    assert best < laps["fixed"] - 0.01
    assert oracle.metrics["grip_usage_max"] <= 1.0 + 5 * GRIP_TOLERANCE
    # its wing settings are inside the actuator's position limits
    cfg = ControllerConfig()
    assert oracle.trace["alpha_deg"].between(cfg.alpha_min_deg, cfg.alpha_max_deg).all()
    assert oracle.trace["camber"].between(cfg.camber_min, cfg.camber_max).all()


@pytest.mark.slow
def test_oracle_exists_only_in_the_qss_solver():
    car = vehicle()
    with pytest.raises(ValueError, match="only in the quasi-steady solver.*sim.method=qss"):
        simulate_lap(T.sprint(), car, controller("oracle", car), plant(), SimConfig(method="ode"))


@pytest.mark.slow
@pytest.mark.parametrize("method", ["qss", "ode"])
def test_a_decider_equal_to_the_plant_believes_exactly_what_the_plant_makes(method):
    car = vehicle()
    ctl = controller("predictive", car)
    m = simulate_lap(T.sprint(), car, ctl, plant(), SimConfig(method=method, compare_fixed=False)).metrics
    for key in (
        "belief_downforce_err_mean_n",
        "belief_downforce_err_max_n",
        "belief_drag_err_mean_n",
        "belief_drag_err_max_n",
    ):
        assert m[key] <= 1e-9, key
    assert m["energy_wing_drag_believed_kj"] == pytest.approx(m["energy_wing_drag_kj"], abs=1e-9)


@pytest.mark.slow
def test_a_drag_biased_decider_believes_more_drag_energy():
    from aerorom.simulation.sensitivity import DegradedAero

    car = vehicle()
    biased = DegradedAero(plant(), cd_bias=0.3)
    ctl = build_controller(ControllerConfig(kind="fixed"), biased, car)
    r = simulate_lap(T.sprint(), car, ctl, plant(), SimConfig(method="qss", compare_fixed=False))
    m, tr = r.metrics, r.trace
    # fixed wing: the induced drag is believed right, the section drag 30 % high
    section = (
        0.5
        * car.rho
        * tr["airspeed"] ** 2
        * car.wing_area
        * plant().coefficients(tr["alpha_deg"], tr["camber"], tr["re"])[1]
    )
    assert np.allclose(tr["wing_drag_believed_n"] - tr["wing_drag_n"], 0.3 * section, rtol=1e-9, atol=1e-9)
    assert m["belief_downforce_err_max_n"] <= 1e-9
    assert m["energy_wing_drag_believed_kj"] > 1.1 * m["energy_wing_drag_kj"]
    assert m["belief_drag_err_max_n"] == pytest.approx(float((0.3 * section).max()), rel=1e-9)


@pytest.mark.slow
def test_wing_envelope_covers_every_circuit_for_both_cars():
    """The wing model's envelope (the wing dataset's: Re 1.5e5-2e6, alpha -8..20, camber 0-0.06) holds the
    controller's queries on every circuit: the fixed-wing lap's Reynolds numbers on all racelines for both cars,
    and the predictive controller's own out-of-envelope share on the slowest circuit (Montreal's hairpin)."""
    from aerorom.simulation.track import TrackConfig, build_track
    from tests.helpers.sim import wing_plant

    table = wing_plant()
    lo, hi = table.envelope["re"]
    sim = SimConfig(method="qss", compare_fixed=False, ds_m=10.0)
    names = sorted(p.stem for p in (TRACKS_DIR / "racelines").glob("*.csv"))
    assert len(names) >= 20
    for car_name in ("default", "f1"):
        car = vehicle_from_conf(car_name, table)
        for name in names:
            track = build_track(TrackConfig(kind="circuit", name=name), TRACKS_DIR)
            if name == "Montreal":
                ctl = build_controller(ControllerConfig(kind="predictive"), table, car)
                m = simulate_lap(track, car, ctl, table, SimConfig(method="qss", compare_fixed=False)).metrics
                assert m["rom_out_of_envelope_frac"] <= 0.01, (car_name, name)
            tr = simulate_lap(
                track, car, build_controller(ControllerConfig(kind="fixed"), table, car), table, sim
            ).trace
            outside = ~tr["re"].between(lo, hi)
            assert outside.mean() <= 0.01, (car_name, name, tr["re"].min(), tr["re"].max())


# ------------------------------------------------------------------ the QSS passes against a per-point reference


def _reference_profile(car, s, kappa, cl, cd, head, closed, v_start, heun=True):
    """The QSS passes one node at a time, straight from car.accel_limit: a backward braking pass from the slowest
    corner, then forward passes until a flying lap ends at its start speed (closed); free acceleration, braking
    envelope, acceleration under it (open). Heun steps whose predictor is capped by the limit."""
    from aerorom.simulation.qss import FLYING_LAP_PASSES

    ds = float(s[1] - s[0])
    vlim = car.cornering_speed_limit(kappa, car.wing_area * cl, head)

    def run(order, cap, v0, braking):
        def limit(k, speed):
            return car.accel_limit(speed, speed + float(head[k]), float(kappa[k]), float(cl[k]), float(cd[k]), braking)

        v = [float(x) for x in cap]
        v[order[0]] = min(v0, v[order[0]])
        for i, j in zip(order[:-1], order[1:]):
            a_i = limit(i, v[i])
            u = v[i] ** 2 + 2.0 * ds * a_i
            if heun and u > 0:
                u = v[i] ** 2 + ds * (a_i + limit(j, min(math.sqrt(u), cap[j])))
            assert u > 0
            v[j] = min(v[j], math.sqrt(u))
        return np.array(v)

    if not closed:
        order = list(range(len(s)))
        v_b = run(order[::-1], vlim, run(order, vlim, v_start, False)[-1], True)
        return run(order, np.minimum(vlim, v_b), v_start, False)
    m = len(s) - 1
    start = int(np.argmin(vlim[:m]))
    order = [(start + k) % m for k in range(m + 1)]
    cap = np.minimum(vlim[:m], run(order[::-1], vlim[:m], float(vlim[start]), True))
    v0 = float(cap[start])
    for _ in range(FLYING_LAP_PASSES):
        v = run(order, cap, v0, False)
        if v[start] >= v0 * (1.0 - 1e-6):
            break
        v0 = float(v[start])
    return np.append(v, v[0])


@pytest.mark.slow
@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize("car_index", range(4))
def test_speed_profile_equals_a_per_point_reference(car_index, closed):
    """On a small track with wind and a wing whose lift and drag change along it, the solver's passes (array steps
    from the limit, Vehicle.accel_limit's steps below it) give the per-point reference's speeds, Heun and Euler."""
    from aerorom.simulation.qss import speed_profile

    def hairpins(s):
        return np.where(np.sin(s / 90.0) > 0.6, 1.0 / 25.0, 0.0) + np.where(s % 700 < 120, 1 / 60.0, 0.0)

    car = branch_cars()[car_index]
    track = T.from_curvature("hairpins", hairpins, 1400.0, closed=True) if closed else T.sprint()
    s, kappa = track.grid(5.0)
    cl, cd = 1.0 + 0.4 * np.sin(s / 40.0), 0.12 + 0.05 * np.cos(s / 65.0)
    head = 4.0 * np.sin(s / 150.0)
    for heun in (True, False):
        v, _ = speed_profile(car, s, kappa, cl, cd, head, closed, 20.0, heun)
        ref = _reference_profile(car, s, kappa, cl, cd, head, closed, 20.0, heun)
        np.testing.assert_allclose(v, ref, rtol=1e-12, atol=0)


def test_limits_check_all_at_once_gives_the_per_segment_verdict():
    """check_limits passes the solver's lap and rejects a tampered one (a node driven 10 % slower: braking into it
    and accelerating out of it harder than the car can), naming the segment."""
    from aerorom.simulation.qss import LimitViolation, check_limits, speed_profile

    car = vehicle("f1")
    track = T.sprint()
    s, kappa = track.grid(5.0)
    cl, cd, head = np.full_like(s, 1.2), np.full_like(s, 0.1), np.zeros_like(s)
    v, vlim = speed_profile(car, s, kappa, cl, cd, head, False, 20.0)
    check_limits(car, s, v, kappa, cl, cd, head, vlim)
    tampered = v.copy()
    tampered[40] *= 0.9
    with pytest.raises(LimitViolation, match=rf"s={s[39]:.1f}-{s[40]:.1f} m"):
        check_limits(car, s, tampered, kappa, cl, cd, head, vlim)
