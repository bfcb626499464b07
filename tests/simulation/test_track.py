"""Tracks: the sprint's curvature, circles, real circuits from CSV (smooth curvature, closed loops).

Bad track files and configs, figure-eights: tests/simulation/test_robustness.py."""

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
    x, y, _ = T.read_xy_lines(TRACKS_DIR / "racelines" / "Spielberg.csv")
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


@pytest.mark.parametrize("path", sorted(TRACKS_DIR.glob("*/*.csv")), ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_every_shared_track_file_loads(path):
    for smoothing in (0.02, 0.3):  # conf/track/circuit.yaml and conf/track/csv.yaml
        tr = T.from_csv(path, smoothing_m=smoothing)
        assert abs(tr.turning_rad) == pytest.approx(2 * math.pi, rel=0.01)
        assert 1000 < tr.length < 10000
