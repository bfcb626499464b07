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


@pytest.mark.slow  # spawns worker processes
def test_the_table_is_the_same_whatever_the_number_of_worker_processes():
    from aerorom.simulation import track as tracks
    from aerorom.simulation.compare import compare_controllers
    from aerorom.simulation.lap import SimConfig
    from tests.helpers.sim import plant, rom_aero, vehicle

    cases = [(tracks.sprint(), vehicle()), (tracks.circle(80.0), vehicle())]
    deciders = {"rom": rom_aero(), "xfoil_table": plant()}
    kinds = ("fixed", "drs", "objective", "oracle")
    sim = SimConfig(method="qss", compare_fixed=False)
    timing = ["controller_step_mean_ms", "controller_step_p99_ms"]  # wall clock: differs run to run
    serial = compare_controllers(cases, plant(), deciders, kinds=kinds, sim=sim, progress=False, workers=1)
    parallel = compare_controllers(cases, plant(), deciders, kinds=kinds, sim=sim, progress=False, workers=2)
    assert len(serial) == 2 * (3 + 2)  # passive kinds once, the objective controller once per decider
    pd.testing.assert_frame_equal(serial.drop(columns=timing), parallel.drop(columns=timing), check_exact=True)


def test_laps_table_gives_each_controllers_share_of_the_oracle_gain_from_the_laps_files(tmp_path):
    """The table of laps already driven (aerorom-simulate's metrics files): share = (fixed - lap) / (fixed -
    oracle); a missing lap names its file."""
    import json

    from aerorom.simulation.compare import laps_table

    laps = {"fixed": 70.0, "drs": 69.7, "predictive": 69.6, "oracle": 69.5}
    for controller, lap in laps.items():
        path = tmp_path / f"s1223_{controller}" / "A.json"
        path.parent.mkdir()
        metrics = {"lap_time_s": lap, "energy_drag_kj": 100.0 - lap, "energy_wing_drag_kj": 1.0, "v_max_kmh": 300.0}
        path.write_text(json.dumps(metrics))
    table = laps_table(tmp_path, {k: f"s1223_{k}" for k in laps}, ["A"]).set_index("controller")
    share = table["gain_vs_fixed_pct_of_oracle"]
    assert share["drs"] == pytest.approx(60.0) and share["predictive"] == pytest.approx(80.0)
    assert share["oracle"] == pytest.approx(100.0) and share["fixed"] == 0.0
    assert table.loc["drs", "energy_drag_kj"] == pytest.approx(30.3) and table.loc["drs", "experiment"] == "s1223_drs"
    assert summary(table.reset_index())["predictive_mean_gain_pct_of_oracle"] == pytest.approx(80.0)
    with pytest.raises(FileNotFoundError, match="s1223_fixed/B.json"):
        laps_table(tmp_path, {k: f"s1223_{k}" for k in laps}, ["B"])


def test_the_2026_laps_table_carries_the_balance_shift_and_each_of_the_six_controllers_share(tmp_path):
    """The 2026 car's laps (two wings: their metrics carry aero_balance_shift_max_pct) under the labels the stage
    uses, two_mode and partial among them: each a row with its shift and its share of the oracle's gain; the
    headline figures hold each controller's largest shift on any circuit. A single-wing table has no such column."""
    import json

    from aerorom.simulation.compare import BALANCE_SHIFT, laps_table

    laps = {"fixed": 70.0, "drs": 69.8, "two_mode": 69.7, "partial": 69.9, "predictive": 69.6, "oracle": 69.5}
    shift = {"fixed": 0.0, "drs": 1.5, "two_mode": 0.4, "partial": 2.5, "predictive": 0.8, "oracle": 1.0}
    for track, extra in (("A", 0.0), ("B", 1.0)):  # circuit B: every lap 1 s slower, every shift 1 pp larger
        for controller, lap in laps.items():
            path = tmp_path / f"aa2026_{controller}" / f"{track}.json"
            path.parent.mkdir(exist_ok=True)
            metrics = {"lap_time_s": lap + extra, "energy_drag_kj": 100.0, "energy_wing_drag_kj": 10.0}
            path.write_text(json.dumps(metrics | {BALANCE_SHIFT: shift[controller] + extra}))
    table = laps_table(tmp_path, {k: f"aa2026_{k}" for k in laps}, ["A", "B"])
    assert list(table["controller"]) == [*laps, *laps]
    a = table[table["track"] == "A"].set_index("controller")
    assert a.loc["partial", BALANCE_SHIFT] == 2.5 and a.loc["two_mode", "experiment"] == "aa2026_two_mode"
    assert a.loc["two_mode", "gain_vs_fixed_pct_of_oracle"] == pytest.approx(60.0)
    assert a.loc["partial", "gain_vs_fixed_pct_of_oracle"] == pytest.approx(20.0)
    headline = summary(table)
    assert headline["partial_aero_balance_shift_max_pct"] == 3.5  # circuit B's
    assert headline["two_mode_mean_gain_pct_of_oracle"] == pytest.approx(60.0)
    assert {f"{k}_{BALANCE_SHIFT}" for k in laps} <= set(headline)
    for controller, lap in (("fixed", 70.0), ("oracle", 69.5)):  # the S1223 rear wing alone: no balance shift
        path = tmp_path / "single" / f"s1223_{controller}" / "A.json"
        path.parent.mkdir(parents=True)
        path.write_text(json.dumps({"lap_time_s": lap, "energy_drag_kj": 100.0, "energy_wing_drag_kj": 10.0}))
    single = laps_table(tmp_path / "single", {"fixed": "s1223_fixed", "oracle": "s1223_oracle"}, ["A"])
    assert BALANCE_SHIFT not in single and not any(k.endswith(BALANCE_SHIFT) for k in summary(single))


def test_a_single_wing_car_is_compared_without_the_two_wing_strategies():
    """compare drives every controller kind by default: two_mode (a two-wing car's rule) is left out for a car with
    only a rear wing instead of stopping the table."""
    from aerorom.simulation import track as tracks
    from aerorom.simulation.compare import compare_controllers
    from aerorom.simulation.lap import SimConfig
    from tests.helpers.sim import plant, vehicle

    cases = [(tracks.circle(80.0), vehicle())]
    table = compare_controllers(
        cases, plant(), {}, kinds=("fixed", "two_mode"), sim=SimConfig(method="qss"), progress=False, workers=1
    )
    assert table["controller"].tolist() == ["fixed"]


def test_laps_taken_from_an_earlier_table_are_its_own_and_the_rest_equal_a_full_run(tmp_path):
    """compare_controllers(driven=...): the pipeline's compare takes compare_table's laps (those not deciding with
    the ROM) from its CSV. Rows read back from the CSV are bit for bit the table's; only the missing laps are
    driven (a driven row edited in the CSV comes back edited), and the table equals a run that drives them all."""
    from aerorom.io import write_csv
    from aerorom.simulation import track as tracks
    from aerorom.simulation.compare import compare_controllers, read_driven
    from aerorom.simulation.lap import SimConfig
    from tests.helpers.sim import plant, rom_aero, vehicle

    cases = [(tracks.sprint(), vehicle())]
    kinds, sim = ("fixed", "objective", "oracle"), SimConfig(method="qss", compare_fixed=False)
    timing = ["controller_step_mean_ms", "controller_step_p99_ms"]  # wall clock: differs run to run
    both = {"rom": rom_aero(), "xfoil_table": plant()}
    full = compare_controllers(cases, plant(), both, kinds=kinds, sim=sim, progress=False)
    table_only = compare_controllers(cases, plant(), {"xfoil_table": plant()}, kinds=kinds, sim=sim, progress=False)
    assert "rom" not in set(table_only["aero"])
    path = write_csv(tmp_path / "compare_qss.csv", table_only)
    merged = compare_controllers(cases, plant(), both, kinds=kinds, sim=sim, progress=False, driven=read_driven(path))
    pd.testing.assert_frame_equal(merged.drop(columns=timing), full.drop(columns=timing), check_exact=True)

    edited = table_only.copy()
    edited.loc[edited["controller"] == "objective", "lap_time_s"] += 1.0  # the table-decided objective lap
    write_csv(path, edited)
    again = compare_controllers(cases, plant(), both, kinds=kinds, sim=sim, progress=False, driven=read_driven(path))
    by = again.set_index(["controller", "aero"])["lap_time_s"]
    ref = full.set_index(["controller", "aero"])["lap_time_s"]
    assert by[("objective", "xfoil_table")] == ref[("objective", "xfoil_table")] + 1.0  # taken, not driven
    assert by[("objective", "rom")] == ref[("objective", "rom")]  # driven


def test_a_missing_or_foreign_driven_table_is_named(tmp_path):
    from aerorom.simulation.compare import read_driven

    with pytest.raises(FileNotFoundError, match=r"compare\.driven: no table at .*nope\.csv"):
        read_driven(tmp_path / "nope.csv")
    (tmp_path / "other.csv").write_text("track,lap_time_s\nA,70.0\n")
    with pytest.raises(ValueError, match=r"other\.csv: not a comparison table, missing columns \['vehicle'"):
        read_driven(tmp_path / "other.csv")


def test_compare_deciders_names_a_bad_decider():
    from aerorom.simulation.compare import CompareConfig

    with pytest.raises(ValueError, match=r"compare\.deciders must be a non-empty list of rom\|xfoil_table"):
        CompareConfig(deciders=["neuralfoil"])
    with pytest.raises(ValueError, match=r"compare\.deciders"):
        CompareConfig(deciders=[])
