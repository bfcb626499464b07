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
    assert "aero_balance_shift" not in (out / "laps.md").read_text()  # a single-wing lap has no such column
    assert (out / "lap_time_bars_laps.png").stat().st_size > 5_000
    assert json.loads((tmp_path / "laps.json").read_text())["oracle_mean_gain_pct_of_oracle"] == 100.0


def test_the_2026_stages_laps_override_tables_the_six_controllers_with_the_balance_shift(make_cfg, tmp_path):
    """compare_2026's own compare.laps override (read from dvc.yaml) through real Hydra: the six labels, two_mode
    and partial among them, each a row; the balance shift in the CSV, the Markdown and the metrics JSON."""
    import shlex

    import yaml

    from tests.helpers.sim import REPO

    cmd = yaml.safe_load((REPO / "dvc.yaml").read_text())["stages"]["compare_2026"]["cmd"]
    laps = next(arg for arg in shlex.split(cmd) if arg.startswith("+compare.laps="))
    controllers = ["fixed", "drs", "two_mode", "partial", "predictive", "oracle"]
    for i, controller in enumerate(controllers):
        path = tmp_path / "metrics" / "simulate" / f"aa2026_{controller}" / "Sakhir.json"
        path.parent.mkdir(parents=True)
        metrics = {"lap_time_s": 70.0 - i / 10, "energy_drag_kj": 20000.0, "energy_wing_drag_kj": 700.0}
        path.write_text(json.dumps(metrics | {"aero_balance_shift_max_pct": float(i)}))
    out = tmp_path / "table"
    cfg = make_cfg(
        laps, "compare.circuits=[Sakhir]", f"compare.out_dir={out}", f"compare.metrics_file={tmp_path / 'm.json'}"
    )
    headline = run(cfg)
    table = pd.read_csv(out / "laps.csv")
    assert list(table["controller"]) == controllers and list(table["aero_balance_shift_max_pct"]) == [0, 1, 2, 3, 4, 5]
    assert "aero_balance_shift_max_pct" in (out / "laps.md").read_text().splitlines()[0]
    written = json.loads((tmp_path / "m.json").read_text())
    assert written == pytest.approx(headline) and written["partial_aero_balance_shift_max_pct"] == 3.0
    assert written["predictive_mean_gain_pct_of_oracle"] == pytest.approx(80.0)


@pytest.mark.slow  # drives laps twice and trains a tiny ROM (~7 s)
def test_the_pipelines_split_table_needs_no_model_and_the_rom_run_drives_only_the_roms_laps(make_cfg, tmp_path):
    """compare_table's run (compare.deciders=[xfoil_table]) reads no model: in a fresh clone it starts before any
    is trained. compare's run (compare.driven=<that CSV>) keeps those laps as they are and adds the ROM's."""
    from tests.helpers.sim import rom_dir, sim_overrides

    common = [*sim_overrides(), "compare.circuits=[]", "compare.workers=1", "compare.metrics_file=null"]
    table_cfg = make_cfg(
        *common,
        "compare.deciders=[xfoil_table]",
        f"compare.out_dir={tmp_path / 'table'}",
        "paths.models_dir=/nonexistent",
    )
    run(table_cfg)
    table = pd.read_csv(tmp_path / "table" / "compare_qss.csv")
    assert set(table["aero"]) == {"none", "xfoil_table"}
    rom_cfg = make_cfg(
        *common,
        f"compare.driven={tmp_path / 'table' / 'compare_qss.csv'}",
        f"compare.out_dir={tmp_path / 'all'}",
        f"paths.models_dir={rom_dir().parent}",
        f"model.name={rom_dir().name}",
    )
    run(rom_cfg)
    merged = pd.read_csv(tmp_path / "all" / "compare_qss.csv")
    assert set(merged["aero"]) == {"none", "xfoil_table", "rom"}
    kept = merged[merged["aero"] != "rom"].reset_index(drop=True)
    pd.testing.assert_frame_equal(kept[table.columns], table, check_exact=True)  # timings too: not driven again
    assert merged["rom_minus_table_s"].notna().sum() == (merged["aero"] == "rom").sum() > 0
