"""Robustness of the simulation layer: hostile track files and configs, and the solvers' physical limits, in both
solvers (QSS and ODE), with the real XFOIL table as the plant and the real circuits in /work/shared/tracks.

Issue 12 case -> test (module), for tracks and solvers:

- A coordinate of 1e7 m (534 GiB allocation) or 1e300 (SciPy's bare "Invalid inputs.") names the file and line
    -> test_a_bad_row_is_refused_naming_its_file_and_line_without_allocating (here)
- Point spacing, extent, closure checked, naming file and line -> test_wild_point_names_its_line,
    test_a_bad_row_is_refused_naming_its_file_and_line_without_allocating (inf, malformed rows, repeated points),
    test_open_curve_is_not_a_closed_loop, test_too_few_points_is_an_error,
    test_an_empty_or_header_only_file_has_too_few_points, test_nan_names_file_and_line,
    test_malformed_value_names_line, test_a_missing_track_file_is_named,
    test_a_binary_track_file_names_the_file_and_line, test_a_ring_in_millimetres_is_refused_naming_the_file,
    test_a_line_going_round_twice_is_refused_not_driven_as_a_double_lap (here)
- The figure-eight: never a suggested fix that does not work -> test_figure_eight_loads_with_zero_turns_and_drives
    (now accepted and driven), test_kinked_line_is_refused_without_a_false_remedy,
    test_noisy_line_is_refused_and_the_suggested_smoothing_works (a remedy named is one that works) (here)
- Bad track names and configs -> test_unknown_circuit_lists_known_ones, test_bad_track_config_values (here);
    a csv track without a path: test_csv_track_needs_a_path (tests/apps/test_simulate_app.py)
- vehicle.power_w=0: no lap from a car without power, in every solver
    -> test_car_without_power_cannot_hold_a_flying_lap, test_a_car_without_power_stops_on_a_circle_in_both_solvers,
       test_car_that_cannot_move_is_reported (here); through the app:
       test_a_car_without_power_gets_an_error_not_a_lap_time (tests/apps/test_robustness.py)
- Grip usage <= 1 in both solvers -> test_grip_usage_never_exceeds_one (here); at the cornering limit:
    test_steady_speed_on_a_circle_with_downforce (tests/simulation/test_lap.py)
- No energy from nowhere -> test_energy_balance_ode_active_wing, test_coast_down_matches_closed_form,
    test_terminal_speed_from_power_and_drag (tests/simulation/test_lap.py)
- Non-physical vehicle -> test_non_physical_vehicle_is_a_config_error_naming_the_key,
    test_non_physical_wing_is_a_config_error (here); bad controller/sim keys:
    test_bad_controller_config_names_the_key (tests/simulation/test_control.py),
    test_bad_config_is_rejected_naming_the_key (tests/apps/test_robustness.py)
- Aero queries outside the table -> test_out_of_envelope_queries_are_clipped_and_flagged, test_nan_query_is_an_error,
    test_table_errors_name_the_problem (tests/simulation/test_aero.py)

Issue 25 items 11-12 (simulation parts) -> test (here):

- 11: no drive energy from a car without power (QSS once 0.0009 kJ)
    -> test_a_car_without_power_gains_no_energy_in_either_solver
- 12: a headerless 3-column file -> test_a_headerless_file_says_its_header_is_missing; negative widths ->
    test_a_negative_track_width_is_refused_naming_the_file_and_column; a circle of radius <= 0.05 m or 1e6 m (a
    506 MB trace) -> test_a_circle_outside_the_physical_radii_is_refused_naming_track_radius_m,
    test_the_tightest_and_the_largest_circle_accepted_drive
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from aerorom.config import ConfigError, to_schema
from aerorom.simulation import simulate_lap
from aerorom.simulation import track as T
from aerorom.simulation.lap import SimConfig
from aerorom.simulation.record import CarStopped
from aerorom.simulation.vehicle import VehicleConfig
from tests.helpers.sim import GRIP_TOLERANCE, TRACKS_DIR, controller, plant, ring_rows, vehicle
from tests.helpers.sim import write_track as _write


# ------------------------------------------------------------------------------------------------ track files
def test_too_few_points_is_an_error(tmp_path):
    path = _write(tmp_path / "short.csv", [f"{i},{i * i}" for i in range(5)])
    with pytest.raises(T.TrackError, match="only 5 points"):
        T.from_csv(path)


def test_nan_names_file_and_line(tmp_path):
    rows = [f"{100 * math.cos(t):.3f},{100 * math.sin(t):.3f}" for t in np.linspace(0, 6.2, 50)]
    rows[9] = "nan,3.0"
    path = _write(tmp_path / "nan.csv", rows)
    with pytest.raises(T.TrackError, match=r"nan\.csv:11: NaN"):
        T.from_csv(path)


def test_malformed_value_names_line(tmp_path):
    rows = [f"{i},{i}" for i in range(30)]
    rows[3] = "1.0,abc"
    with pytest.raises(T.TrackError, match=r":5: not a number"):
        T.from_csv(_write(tmp_path / "bad.csv", rows))


def test_open_curve_is_not_a_closed_loop(tmp_path):
    rows = [f"{100 * math.cos(t):.3f},{100 * math.sin(t):.3f}" for t in np.linspace(0, math.pi, 60)]  # half circle
    with pytest.raises(T.TrackError, match="not a closed loop"):
        T.from_csv(_write(tmp_path / "half.csv", rows))


def test_unknown_circuit_lists_known_ones():
    cfg = T.TrackConfig(kind="circuit", name="Atlantis")
    with pytest.raises(T.TrackError, match="known circuits: .*Spielberg"):
        T.build_track(cfg, TRACKS_DIR)


def test_bad_track_config_values():
    with pytest.raises(ValueError, match="radius_m"):
        T.TrackConfig(kind="circle", radius_m=-3)
    with pytest.raises(ValueError, match="track.kind"):
        T.TrackConfig(kind="oval")


@pytest.mark.parametrize("header", ["", "# x_m,y_m"])
def test_an_empty_or_header_only_file_has_too_few_points(tmp_path, header):
    path = tmp_path / "empty.csv"
    path.write_text(header + "\n" if header else "")
    with pytest.raises(T.TrackError, match=r"empty\.csv: only 0 points"):
        T.from_csv(path)


def test_a_missing_track_file_is_named(tmp_path):
    for missing in (tmp_path / "nope.csv", tmp_path):  # no file, and a folder where a file was meant
        with pytest.raises(T.TrackError, match=f"track file not found: {missing}"):
            T.from_csv(missing)


# a bad row of a track file: (which row, what the user wrote there: None repeats the previous point, the message)
BAD_ROWS = {
    "infinite": (50, "inf,0.0", r":52: NaN or infinite"),
    "minus-infinite": (50, "-inf,0.0", r":52: NaN or infinite"),
    "semicolon": (10, "100.0;0.0", r":12: expected 2 comma-separated values"),
    "one-value": (10, "1.0", r":12: expected 2 comma-separated values"),
    "three-values": (10, "1.0,2.0,3.0", r":12: expected 2 comma-separated values"),
    "repeated-point": (51, None, r":53: this point coincides with the previous one"),
    "1e7-metres": (40, "1e7,0.0", r":42: coordinate .* beyond"),  # once a 534 GiB allocation
    "1e300-metres": (40, "1e300,0.0", r":42: coordinate .* beyond"),  # once SciPy's bare "Invalid inputs."
}


@pytest.mark.parametrize("case", BAD_ROWS)
def test_a_bad_row_is_refused_naming_its_file_and_line_without_allocating(tmp_path, case):
    index, row, message = BAD_ROWS[case]
    rows = ring_rows()
    rows[index] = rows[index - 1] if row is None else row
    with pytest.raises(T.TrackError, match=r"bad\.csv" + message):
        T.from_csv(_write(tmp_path / "bad.csv", rows))


def test_wild_point_names_its_line(tmp_path):
    rows = ring_rows()
    rows[70] = "300.0,300.0"  # 400 m off a ring sampled every ~3 m
    with pytest.raises(T.TrackError, match=r"wild\.csv:72: .* median spacing"):
        T.from_csv(_write(tmp_path / "wild.csv", rows))


def test_noisy_line_is_refused_and_the_suggested_smoothing_works(tmp_path):
    x, y, _ = T.read_xy_lines(TRACKS_DIR / "racelines" / "Spielberg.csv")
    rng = np.random.default_rng(1)
    nx, ny = x + rng.normal(0, 0.5, x.size), y + rng.normal(0, 0.5, y.size)
    path = _write(tmp_path / "noisy.csv", [f"{a:.4f},{b:.4f}" for a, b in zip(nx, ny)])
    with pytest.raises(T.TrackError, match=r"noisy\.csv: the line is noisy or broken") as info:
        T.from_csv(path, smoothing_m=0.02)
    suggested = float(info.value.args[0].split("track.smoothing_m=")[1].split(" ")[0])
    tr = T.from_csv(path, smoothing_m=suggested)
    assert abs(tr.turning_rad) == pytest.approx(2 * math.pi, rel=0.01)


def test_kinked_line_is_refused_without_a_false_remedy(tmp_path):
    rows = ring_rows(400, 100.0)  # ~1.6 m spacing
    for i in range(100, 110):  # a saw-tooth of 1.5 m across the line
        t = 2 * math.pi * i / 400
        r = 100.0 + (1.5 if i % 2 else -1.5)
        rows[i] = f"{r * math.cos(t):.4f},{r * math.sin(t):.4f}"
    with pytest.raises(T.TrackError, match=r"kink\.csv: the line is noisy or broken") as info:
        T.from_csv(_write(tmp_path / "kink.csv", rows), smoothing_m=0.0)
    message = info.value.args[0]
    if "track.smoothing_m=" in message:  # a remedy is only ever named if it was tried and works
        value = float(message.split("track.smoothing_m=")[1].split(" ")[0])
        T.from_csv(tmp_path / "kink.csv", smoothing_m=value)
    else:
        assert "needs fixing" in message


def _lemniscate(a=200.0, step=5.0):
    """Bernoulli's lemniscate (a figure-eight, ~1050 m for a=200), sampled about every `step` m."""
    t = np.linspace(0, 2 * math.pi, 20000, endpoint=False)
    x, y = a * np.cos(t) / (1 + np.sin(t) ** 2), a * np.sin(t) * np.cos(t) / (1 + np.sin(t) ** 2)
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    keep = np.searchsorted(arc, np.arange(0.0, arc[-1] - step / 2, step))
    return x[keep], y[keep]


@pytest.mark.slow
def test_figure_eight_loads_with_zero_turns_and_drives(tmp_path):
    x, y = _lemniscate()
    path = _write(tmp_path / "eight.csv", [f"{a:.4f},{b:.4f}" for a, b in zip(x, y)])
    tr = T.from_csv(path, smoothing_m=0.02)
    assert tr.turning_rad == pytest.approx(0.0, abs=0.05)
    assert tr.length == pytest.approx(1048.8, rel=5e-3)  # the lemniscate's arc length 5.2441 a
    assert np.any(tr.kappa > 0.005) and np.any(tr.kappa < -0.005)  # both lobes, opposite senses
    car = vehicle()
    ctl = controller("fixed", car, track=tr)
    lap = simulate_lap(tr, car, ctl, plant(), SimConfig(method="qss"))
    assert 10.0 < lap.metrics["lap_time_s"] < 40.0


# --------------------------------------------------------------------------------------------- vehicle config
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


# ------------------------------------------------------------------------------------------- solver limits
def test_car_without_power_cannot_hold_a_flying_lap():
    """No power on a closed circle: a flying lap (exit speed = entry speed) does not exist; the QSS says so."""
    car = vehicle(power_w=0.0)
    with pytest.raises(CarStopped, match="not enough power"):
        simulate_lap(T.circle(100.0), car, controller("fixed", car), plant(), SimConfig(method="qss"))


@pytest.mark.parametrize("method", ["qss", "ode"])
def test_a_car_without_power_stops_on_a_circle_in_both_solvers(method):
    """What `aerorom-simulate vehicle.power_w=0 track=circle` asks: no lap time, in either solver."""
    car = vehicle(power_w=0.0)
    with pytest.raises(CarStopped, match="not enough power"):
        simulate_lap(T.circle(100.0), car, controller("objective", car), plant(), SimConfig(method=method))


@pytest.mark.slow
@pytest.mark.parametrize("method", ["qss", "ode"])
@pytest.mark.parametrize("case", ["sprint", "Spielberg"])
def test_grip_usage_never_exceeds_one(method, case):
    """Neither solver's trace uses more grip than the tyres have (QSS: the passes' Heun steps are within the limits
    at one end of each segment, the usage is taken there)."""
    if case == "sprint":
        track, car, kind = T.sprint(), vehicle(), "predictive"
    else:
        track, car, kind = T.from_csv(TRACKS_DIR / "racelines" / f"{case}.csv", smoothing_m=0.02), vehicle("f1"), "drs"
    result = simulate_lap(track, car, controller(kind, car), plant(), SimConfig(method=method))
    assert 0.9 < result.metrics["grip_usage_max"] <= 1.0 + GRIP_TOLERANCE


def test_car_that_cannot_move_is_reported():
    car = vehicle(power_w=0.0)
    with pytest.raises(CarStopped, match="stops at s="):
        simulate_lap(
            T.from_curvature("long", lambda s: 0.0 * s, 20000.0),
            car,
            controller("fixed", car),
            plant(),
            SimConfig(method="qss", start_speed_mps=10.0),
        )


def test_a_binary_track_file_names_the_file_and_line(tmp_path):
    path = tmp_path / "image.csv"
    path.write_bytes(b"x_m,y_m\n0,0\n\x89PNG\r\n\x1a\n\xff\xfe")
    with pytest.raises(T.TrackError, match=r"image\.csv:3: not a text \(CSV\) file"):
        T.from_csv(path)


def test_a_ring_in_millimetres_is_refused_naming_the_file(tmp_path):
    rows = ring_rows(200, 0.1)  # radius 0.1 m: ~3 mm spacing (coordinates written in the wrong unit)
    with pytest.raises(T.TrackError, match=r"small\.csv: the loop is 0\.628 m long \(at least 20 m\)"):
        T.from_csv(_write(tmp_path / "small.csv", rows))


def test_a_line_going_round_twice_is_refused_not_driven_as_a_double_lap(tmp_path):
    once = ring_rows(200, 100.0)
    twice = once + once  # the same lap written out twice: it closes after two turns
    with pytest.raises(T.TrackError, match=r"twice\.csv: the line goes round 2 times"):
        T.from_csv(_write(tmp_path / "twice.csv", twice))
    assert T.from_csv(_write(tmp_path / "once.csv", once)).length == pytest.approx(2 * math.pi * 100.0, rel=1e-3)


@pytest.mark.slow
@pytest.mark.parametrize("method", ["qss", "ode"])
def test_a_car_without_power_gains_no_energy_in_either_solver(method):
    """A car with no power reports no drive energy: the QSS trace once showed 0.0009 kJ at the power unit (its
    force balance's finite-difference noise on coasting segments), the ODE none."""
    car = vehicle(power_w=0.0)
    result = simulate_lap(T.sprint(), car, controller("fixed", car), plant(), SimConfig(method=method))
    assert result.metrics["energy_propulsive_kj"] == 0.0
    assert result.metrics["energy_powerunit_kj"] == 0.0
    assert result.metrics["energy_drag_kj"] > 0.0  # it did drive the sprint, coasting


def test_a_headerless_file_says_its_header_is_missing(tmp_path):
    """Three columns and no header once read 'expected 3 comma-separated values, got 3'."""
    path = tmp_path / "three.csv"
    path.write_text("\n".join(f"{row},7.5" for row in ring_rows()) + "\n")
    with pytest.raises(T.TrackError, match=r"three\.csv:1: 3 comma-separated values and no header line: .*x_m,y_m"):
        T.from_csv(path)


@pytest.mark.parametrize("column", [2, 3])
def test_a_negative_track_width_is_refused_naming_the_file_and_column(tmp_path, column):
    rows = [f"{row},6.0,6.5" for row in ring_rows()]
    parts = rows[30].split(",")
    parts[column] = "-2.5"
    rows[30] = ",".join(parts)
    path = _write(tmp_path / "widths.csv", rows, header="# x_m,y_m,w_tr_right_m,w_tr_left_m")
    name = T.WIDTH_COLUMNS[column - 2]
    with pytest.raises(T.TrackError, match=rf"widths\.csv:32: {name}=-2\.5 is negative"):
        T.from_csv(path)


@pytest.mark.parametrize("radius", [0.05, 0.0, 1e6, math.inf, math.nan])
def test_a_circle_outside_the_physical_radii_is_refused_naming_track_radius_m(radius):
    """A radius <= 0.05 m once failed deep in the solver ('energy from nowhere', 're=inf is not a valid query'); a
    radius of 1e6 m drove a 6283 km lap and wrote a 506 MB trace."""
    with pytest.raises(ConfigError, match=r"track\.radius_m must be in \[3, 15915\] m.*got"):
        to_schema({"kind": "circle", "radius_m": radius}, T.TrackConfig, "track")
    with pytest.raises(T.TrackError, match="radius_m must be in"):
        T.circle(radius)


def test_the_tightest_and_the_largest_circle_accepted_drive():
    car = vehicle()
    for radius in (T.MIN_RADIUS_M, T.MAX_CIRCLE_RADIUS_M):
        track = T.build_track(to_schema({"kind": "circle", "radius_m": radius}, T.TrackConfig, "track"))
        result = simulate_lap(track, car, controller("fixed", car), plant(), SimConfig(method="qss"))
        assert result.metrics["lap_time_s"] > 0 and len(result.trace) <= track.length / 5.0 + 2
