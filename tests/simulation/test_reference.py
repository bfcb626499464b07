"""aerorom.simulation.reference: the comparison with TUM's laptime-simulation computes what it says it does."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from aerorom.simulation import reference
from aerorom.simulation import track as T
from aerorom.simulation.control import ControllerConfig
from aerorom.simulation.qss import wing_coefficients_at
from tests.helpers.sim import TRACKS_DIR, plant, vehicle

FIXED = ControllerConfig(kind="fixed")


def test_circle_speed_is_the_cars_own_limit_at_the_wings_lift_at_that_speed():
    car = vehicle("f1")
    speeds = [reference.circle_speed(car, plant(), radius, FIXED) for radius in (15.0, 50.0, 100.0)]
    for radius, v in zip((15.0, 50.0, 100.0), speeds):
        cl, _ = wing_coefficients_at(car, plant(), np.array([FIXED.alpha_deg]), np.array([FIXED.camber]), np.array([v]))
        assert float(car.cornering_speed_limit(1 / radius, car.wing_area * float(cl[0]))) == pytest.approx(v, rel=1e-5)
    assert speeds == sorted(speeds)  # a wider circle is taken faster


def test_drs_lowers_the_lap_time_only_where_it_is_open():
    car, track = vehicle("f1"), T.from_csv(TRACKS_DIR / "racelines" / "Spielberg.csv", smoothing_m=0.02)
    s, _ = track.grid(5.0)
    base = reference.qss_lap(car, plant(), track, FIXED)
    assert reference.qss_lap(car, plant(), track, FIXED, np.zeros(len(s), bool)) == pytest.approx(base, rel=1e-12)
    half = reference.qss_lap(car, plant(), track, FIXED, s < s[-1] / 2)
    everywhere = reference.qss_lap(car, plant(), track, FIXED, np.ones(len(s), bool))
    assert everywhere < half < base


def test_table_puts_each_figure_beside_tums_and_the_summary_judges_the_targets(tmp_path):
    ref = pd.DataFrame(
        {"kind": ["lap", "drs_gain", "circle"], "name": ["Spielberg", "Spielberg", "R50"], "value": [67.4, 0.4, 132.5]}
    )
    table = reference.reference_table(vehicle("f1"), plant(), ref, TRACKS_DIR / "racelines", 0.02)
    lap, circle = table.set_index("kind").loc["lap"], table.set_index("kind").loc["circle"]
    assert lap["error_pct"] == pytest.approx(100 * (lap["model"] / 67.4 - 1))
    assert lap["drs_gain_s"] > 0 and lap["drs_gain_ref_s"] == 0.4 and np.isnan(lap["v_max_ref_kmh"])
    assert circle["error_pct"] == pytest.approx(100 * (circle["model"] / 132.5 - 1))
    summary = reference.summarise(table)
    assert summary["lap_error_pct_max_abs"] == pytest.approx(abs(lap["error_pct"]))
    far = table.assign(error_pct=np.where(table["kind"] == "lap", 2.5, table["error_pct"]))
    assert not reference.summarise(far)["passed"]  # a lap 2.5 % off misses the 2 % target
    files = reference.write_reference(tmp_path, table, summary)
    assert [p.name for p in files] == ["lap_reference.json", "lap_reference.png"] and files[1].stat().st_size > 1000


def test_a_reference_file_without_its_columns_is_named(tmp_path):
    bad = tmp_path / "reference_laptimes.csv"
    bad.write_text("# TUM\nkind,name\nlap,Spielberg\n")
    with pytest.raises(ValueError, match=r"reference_laptimes.csv: reference lap times lack column\(s\) value"):
        reference.read_reference(bad)
    with pytest.raises(FileNotFoundError, match="no reference lap times"):
        reference.read_reference(tmp_path / "none.csv")
