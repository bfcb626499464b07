"""The lap figures: a two-wing lap (vehicle=f1_2026) gets active_aero.png beside the single-wing figures."""

from __future__ import annotations

import numpy as np
import pandas as pd

from aerorom.simulation.lap import LapResult
from aerorom.simulation.plots import plot_lap, zone_spans

SINGLE_WING_FIGURES = ["speed.png", "wing.png", "forces.png"]


def _lap(two_wings: bool, controller: str = "two_mode") -> LapResult:
    """A lap result shaped like the solvers' (the trace columns of the lap contract), values made up."""
    s = np.linspace(0.0, 5000.0, 400)
    zone = ((s > 500.0) & (s < 1500.0)) | ((s > 3000.0) & (s < 3600.0))
    trace = {
        "s": s,
        "t": s / 60.0,
        "v": 60.0 + 20.0 * np.sin(s / 400.0),
        "alpha_deg": np.full_like(s, 5.0),
        "flap_deg": np.where(zone, -10.0, 10.0),
        "cl_wing": np.where(zone, 1.2, 1.97),
        "cd_wing": np.where(zone, 0.012, 0.036),
        "downforce_n": np.full_like(s, 9000.0),
        "drag_n": np.full_like(s, 3000.0),
        "wing_drag_n": np.full_like(s, 400.0),
    }
    if two_wings:
        trace |= {
            "front_flap_deg": np.where(zone, -10.0, 10.0),
            "cl_front_wing": np.where(zone, 1.2, 1.97),
            "cd_front_wing": np.where(zone, 0.012, 0.036),
            "balance_front_pct": np.where(zone, 44.0, 45.0),
            "balance_ref_pct": np.full_like(s, 45.0),
            "zone": zone.astype(float),
        }
    metrics = {"lap_time_s": 80.0, "energy_drag_kj": 15000.0}
    return LapResult(metrics, pd.DataFrame(trace), "qss", "Sakhir", controller, "flap_deg")


def test_a_two_wing_lap_gets_the_active_aero_figure_and_a_single_wing_lap_does_not(tmp_path):
    two = plot_lap(_lap(two_wings=True), None, tmp_path / "two")
    assert [p.name for p in two] == [*SINGLE_WING_FIGURES, "active_aero.png"]
    assert (tmp_path / "two" / "active_aero.png").stat().st_size > 20_000  # three panels drawn, not an empty canvas
    one = plot_lap(_lap(two_wings=False, controller="drs"), None, tmp_path / "one")
    assert [p.name for p in one] == SINGLE_WING_FIGURES
    assert sorted(p.name for p in (tmp_path / "one").iterdir()) == sorted(SINGLE_WING_FIGURES)


def test_the_shaded_zones_are_the_runs_of_straight_mode_nodes():
    trace = pd.DataFrame({"s": [0.0, 10.0, 20.0, 30.0, 40.0, 50.0], "zone": [1.0, 1.0, 0.0, 0.0, 1.0, 1.0]})
    assert zone_spans(trace) == [(0.0, 10.0), (40.0, 50.0)]  # a zone across the line is two runs of the lap's nodes
    assert zone_spans(trace.assign(zone=0.0)) == []  # fixed, drs, predictive, oracle: no zones
    assert zone_spans(trace.drop(columns="zone")) == []
