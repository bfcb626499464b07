"""The comparison table's derived columns: deltas vs fixed and each controller's gain as a share of the oracle's."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from aerorom.simulation.compare import add_deltas, summary


def _row(track, controller, lap, aero="none"):
    return {
        "track": track,
        "controller": controller,
        "aero": aero,
        "lap_time_s": lap,
        "energy_drag_kj": 1.0,
        "controller_step_p99_ms": 0.1,
    }


def test_gain_as_a_share_of_the_oracle_gain():
    table = pd.DataFrame(
        [
            _row("A", "fixed", 70.0),
            _row("A", "drs", 69.7),
            _row("A", "predictive", 69.6, "rom"),
            _row("A", "oracle", 69.5),
            _row("B", "fixed", 80.0),
            _row("B", "drs", 79.9),
            _row("B", "oracle", 79.0),
        ]
    )
    out = add_deltas(table).set_index(["track", "controller"])["gain_vs_fixed_pct_of_oracle"]
    assert out[("A", "drs")] == pytest.approx(60.0)
    assert out[("A", "predictive")] == pytest.approx(80.0)
    assert out[("A", "oracle")] == pytest.approx(100.0) and out[("A", "fixed")] == 0.0
    assert out[("B", "drs")] == pytest.approx(10.0)
    s = summary(add_deltas(table))
    assert s["drs_mean_gain_pct_of_oracle"] == pytest.approx(35.0)


def test_without_an_oracle_row_the_share_is_nan():
    table = pd.DataFrame([_row("A", "fixed", 70.0), _row("A", "drs", 69.7)])
    out = add_deltas(table)
    assert all(math.isnan(x) for x in out["gain_vs_fixed_pct_of_oracle"])
