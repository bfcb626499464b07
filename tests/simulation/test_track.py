"""Tracks: the sprint's curvature, circles, real circuits from CSV (smooth curvature, closed loops), bad files."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aerorom.simulation import track as T
from tests.helpers.sim import TRACKS_DIR


def test_sprint_follows_the_source_study_layout():
    sprint = T.sprint()
    k = lambda s: float(sprint.curvature(s))
    assert sprint.length == pytest.approx(600.0) and not sprint.closed
    assert k(50) == 0.0 and 0 < k(150) < k(250)
    assert k(250) >= 5 * k(150)  # very tight against slight
    assert k(330) > k(390) > 0  # straighter and straighter
    assert all(k(s) == 0.0 for s in (400, 450, 499))


def test_circle_turns_once_with_constant_curvature():
    c = T.circle(80.0)
    assert c.closed and c.length == pytest.approx(2 * math.pi * 80.0)
    assert np.allclose(c.kappa, 1 / 80.0)
    assert c.turning_rad == pytest.approx(2 * math.pi, rel=1e-9)
    assert c.curvature_at(3 * c.length + 1.0) == pytest.approx(1 / 80.0)


@pytest.mark.parametrize(
    "line,name",
    [
        ("racelines", "Spielberg"),
        ("racelines", "Monza" if (TRACKS_DIR / "racelines" / "Monza.csv").exists() else "Sakhir"),
        ("centerlines", "Budapest"),
        ("centerlines", "Norisring"),
    ],
)
def test_real_circuit_curvature_integrates_to_one_turn_and_is_smooth(line, name):
    path = TRACKS_DIR / line / f"{name}.csv"
    tr = T.from_csv(path)
    assert tr.closed and 2000 < tr.length < 7000
    assert abs(tr.turning_rad) == pytest.approx(2 * math.pi, rel=0.01)
    assert np.max(np.abs(tr.kappa)) < 0.2  # no spikes: tightest hairpins are ~ R 8 m on a centre line


def test_spline_curvature_is_robust_to_position_noise_where_raw_differences_are_not():
    x, y = T.read_xy_csv(TRACKS_DIR / "racelines" / "Spielberg.csv")
    rng = np.random.default_rng(0)
    nx, ny = x + rng.normal(0, 0.15, x.size), y + rng.normal(0, 0.15, y.size)
    clean, noisy = T.from_xy("clean", x, y), T.from_xy("noisy", nx, ny)
    s = np.linspace(0, clean.length, 2000, endpoint=False)
    spline_err = np.sqrt(np.mean((noisy.curvature(s * noisy.length / clean.length) - clean.curvature(s)) ** 2))
    raw_err = np.sqrt(np.mean((_raw_difference_curvature(nx, ny) - _raw_difference_curvature(x, y)) ** 2))
    assert spline_err < 0.2 * raw_err
    assert abs(noisy.turning_rad) == pytest.approx(2 * math.pi, rel=0.01)


def _raw_difference_curvature(x, y):
    dx, dy = np.gradient(x), np.gradient(y)
    ddx, ddy = np.gradient(dx), np.gradient(dy)
    return (dx * ddy - dy * ddx) / np.hypot(dx, dy) ** 3


def test_csv_formats_are_detected(tmp_path):
    theta = np.linspace(0, 2 * math.pi, 200, endpoint=False)
    race = tmp_path / "ring.csv"
    race.write_text("# x_m,y_m\n" + "".join(f"{100 * math.cos(t):.4f},{100 * math.sin(t):.4f}\n" for t in theta))
    centre = tmp_path / "ring_centre.csv"
    centre.write_text(
        "# x_m,y_m,w_tr_right_m,w_tr_left_m\n"
        + "".join(f"{100 * math.cos(t):.4f},{100 * math.sin(t):.4f},5.0,5.0\n" for t in theta)
    )
    for path in (race, centre):
        tr = T.from_csv(path)
        assert tr.length == pytest.approx(2 * math.pi * 100, rel=1e-3)
        assert np.median(tr.kappa) == pytest.approx(0.01, rel=2e-3)


def _write(path, rows, header="# x_m,y_m"):
    path.write_text(header + "\n" + "\n".join(rows) + "\n")
    return path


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


def _lemniscate(a=200.0, step=5.0):
    """Bernoulli's lemniscate (a figure-eight, ~1050 m for a=200), sampled about every `step` m."""
    t = np.linspace(0, 2 * math.pi, 20000, endpoint=False)
    x, y = a * np.cos(t) / (1 + np.sin(t) ** 2), a * np.sin(t) * np.cos(t) / (1 + np.sin(t) ** 2)
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    keep = np.searchsorted(arc, np.arange(0.0, arc[-1] - step / 2, step))
    return x[keep], y[keep]


def test_figure_eight_loads_with_zero_turns_and_drives(tmp_path):
    from aerorom.apps import vehicle_from_conf
    from aerorom.simulation import simulate_lap
    from aerorom.simulation.control import ControllerConfig, build_controller
    from aerorom.simulation.lap import SimConfig
    from tests.helpers.sim import plant

    x, y = _lemniscate()
    path = _write(tmp_path / "eight.csv", [f"{a:.4f},{b:.4f}" for a, b in zip(x, y)])
    tr = T.from_csv(path, smoothing_m=0.02)
    assert tr.turning_rad == pytest.approx(0.0, abs=0.05)
    assert tr.length == pytest.approx(1048.8, rel=5e-3)  # the lemniscate's arc length 5.2441 a
    assert np.any(tr.kappa > 0.005) and np.any(tr.kappa < -0.005)  # both lobes, opposite senses
    car = vehicle_from_conf("default", plant())
    ctl = build_controller(ControllerConfig(kind="fixed"), plant(), car, tr)
    lap = simulate_lap(tr, car, ctl, plant(), SimConfig(method="qss"))
    assert 10.0 < lap.metrics["lap_time_s"] < 40.0


@pytest.mark.parametrize("path", sorted(TRACKS_DIR.glob("*/*.csv")), ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_every_shared_track_file_loads(path):
    for smoothing in (0.02, 0.3):  # conf/track/circuit.yaml and conf/track/csv.yaml
        tr = T.from_csv(path, smoothing_m=smoothing)
        assert abs(tr.turning_rad) == pytest.approx(2 * math.pi, rel=0.01)
        assert 1000 < tr.length < 10000


def _ring_rows(n=200, radius=100.0):
    theta = np.linspace(0, 2 * math.pi, n, endpoint=False)
    return [f"{radius * math.cos(t):.4f},{radius * math.sin(t):.4f}" for t in theta]


@pytest.mark.parametrize("value", ["1e7", "1e300"])
def test_huge_coordinate_names_the_line_without_allocating(tmp_path, value):
    rows = _ring_rows()
    rows[40] = f"{value},0.0"
    with pytest.raises(T.TrackError, match=r"far\.csv:42: coordinate .* beyond"):
        T.from_csv(_write(tmp_path / "far.csv", rows))


def test_wild_point_names_its_line(tmp_path):
    rows = _ring_rows()
    rows[70] = "300.0,300.0"  # 400 m off a ring sampled every ~3 m
    with pytest.raises(T.TrackError, match=r"wild\.csv:72: .* median spacing"):
        T.from_csv(_write(tmp_path / "wild.csv", rows))


def test_noisy_line_is_refused_and_the_suggested_smoothing_works(tmp_path):
    x, y = T.read_xy_csv(TRACKS_DIR / "racelines" / "Spielberg.csv")
    rng = np.random.default_rng(1)
    nx, ny = x + rng.normal(0, 0.5, x.size), y + rng.normal(0, 0.5, y.size)
    path = _write(tmp_path / "noisy.csv", [f"{a:.4f},{b:.4f}" for a, b in zip(nx, ny)])
    with pytest.raises(T.TrackError, match=r"noisy\.csv: the line is noisy or broken") as info:
        T.from_csv(path, smoothing_m=0.02)
    suggested = float(info.value.args[0].split("track.smoothing_m=")[1].split(" ")[0])
    tr = T.from_csv(path, smoothing_m=suggested)
    assert abs(tr.turning_rad) == pytest.approx(2 * math.pi, rel=0.01)


def test_kinked_line_is_refused_without_a_false_remedy(tmp_path):
    rows = _ring_rows(400, 100.0)  # ~1.6 m spacing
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
