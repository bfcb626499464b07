"""`aerorom-compare` in its laps mode (compare.laps): the table of laps already driven, through real Hydra."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from aerorom.apps.compare import run


def test_laps_mode_tabulates_the_experiments_laps_without_driving_any(make_cfg, tmp_path):
    for experiment, lap in (("s1223_fixed", 70.0), ("s1223_drs", 69.8), ("s1223_oracle", 69.5)):
        path = tmp_path / "metrics" / "simulate" / experiment / "Sakhir.json"
        path.parent.mkdir(parents=True)
        path.write_text(json.dumps({"lap_time_s": lap, "energy_drag_kj": 20000.0, "energy_wing_drag_kj": 700.0}))
    out = tmp_path / "table"
    cfg = make_cfg(
        "+compare.laps={fixed:s1223_fixed,drs:s1223_drs,oracle:s1223_oracle}",
        "compare.circuits=[Sakhir]",
        f"compare.out_dir={out}",
        f"compare.metrics_file={tmp_path / 'laps.json'}",
    )
    headline = run(cfg)
    assert headline["drs_mean_gain_pct_of_oracle"] == pytest.approx(40.0)
    table = pd.read_csv(out / "laps.csv")
    assert list(table["controller"]) == ["fixed", "drs", "oracle"] and "gain_vs_fixed_pct_of_oracle" in table
    assert (out / "laps.md").read_text().startswith("| track")
    assert (out / "lap_time_bars_laps.png").stat().st_size > 5_000
    assert json.loads((tmp_path / "laps.json").read_text())["oracle_mean_gain_pct_of_oracle"] == 100.0
