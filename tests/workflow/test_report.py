"""aerorom.report: tables beside the source study's figures, figures written, malformed metrics named."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from aerorom.io import write_json
from aerorom.workflow.metrics_files import MetricsFileError, read_metrics
from aerorom.workflow.report.markdown import write_report
from aerorom.workflow.report.source_study import SOURCE_LAP
from aerorom.workflow.report.tables import StudyResults, accuracy_table, lap_table, summary_tables


def _stage_metrics(root: Path) -> Path:
    """Metrics files shaped like the evaluate and simulate stages write them (values arbitrary but distinct)."""
    metrics = root / "metrics"
    for i, variant in enumerate(["tuned", "iteration1", "physics"]):
        write_json(
            metrics / "evaluate" / f"{variant}.json",
            {
                "test_cl_mae": 0.01 * (i + 1),
                "test_cd_mae": 0.001 * (i + 1),
                "test_cl_nmape": 1.0 + i,
                "test_cd_nmape": 5.0 + i,
                "test_cl_r2": 0.99 - i / 100,
                "test_cd_r2": 0.9 - i / 10,
                "rom_query_us": 20.0 + i,
                "xfoil_query_ms": 30.0,
                "speedup_vs_xfoil": 1000.0 + i,
                "note": "text",
            },
        )
    for j, track in enumerate(["Sakhir", "sprint"]):
        for k, experiment in enumerate(["iteration3", "fixed", "drs"]):
            write_json(
                metrics / "simulate" / experiment / f"{track}.json",
                {
                    "lap_time_s": 60.0 + 10 * j + k,
                    "energy_drag_kj": 500.0 + k,
                    "energy_wing_drag_kj": 50.0 + k,
                    "energy_propulsive_kj": 2000.0 + k,
                    "v_max_kmh": 300.0 - k,
                    "controller_step_p99_ms": 0.1 * k,
                    "rom_out_of_envelope_frac": 0.0,
                },
            )
    return metrics


def test_results_are_ordered_the_way_the_study_reads(tmp_path):
    results = StudyResults.load(_stage_metrics(tmp_path))
    assert results.variants == ["physics", "iteration1", "tuned"]
    assert results.experiments == ["fixed", "drs", "iteration3"]
    assert results.tracks == ["sprint", "Sakhir"]
    assert "note" not in results.rom["tuned"]


def test_tables_put_source_figures_beside_this_runs(tmp_path):
    results = StudyResults.load(_stage_metrics(tmp_path))
    accuracy = accuracy_table(results).set_index(["coefficient", "metric"])
    assert accuracy.loc[("drag CD", "R2"), "source iteration1"] == 0.5583
    assert accuracy.loc[("drag CD", "R2"), "source iteration2"] == 0.7467
    assert accuracy.loc[("lift CL", "MAE"), "source iteration2"] == 0.0298  # study kept CL unchanged
    assert accuracy.loc[("drag CD", "range-normalised MAPE (%)"), "tuned"] == 5.0
    laps = lap_table(results, "Sakhir").set_index("experiment")
    assert laps.loc["iteration3", "lap_time_s"] == 60.0 and lap_table(results, "sprint").lap_time_s.iloc[-1] == 70.0
    sprint = lap_table(results, "sprint").set_index("experiment")
    assert sprint.loc["fixed", "source lap_time_s"] == SOURCE_LAP["fixed"][0]
    assert laps.loc["fixed", "source lap_time_s"] != laps.loc["fixed", "source lap_time_s"]  # NaN: not its track
    assert laps.loc["iteration3", "vs fixed s"] == 60.0 - 61.0 and laps.loc["fixed", "vs fixed s"] == 0.0
    assert laps.loc["drs", "source lap_time_s"] != laps.loc["drs", "source lap_time_s"]  # NaN: not in the study


@pytest.mark.slow
def test_write_report_writes_markdown_figures_and_tables(tmp_path):
    metrics = _stage_metrics(tmp_path)
    stage_fig = tmp_path / "reports" / "figures" / "train_tuned_loss.png"
    stage_fig.parent.mkdir(parents=True)
    stage_fig.write_bytes(b"\x89PNG")
    report = write_report(metrics, tmp_path / "reports", extra_figures=[stage_fig])
    text = report.read_text()
    assert "26.58" in text and "1000" in text  # source speedup beside this run's
    assert "### Sakhir" in text and "### sprint" in text
    assert "![train_tuned_loss](figures/train_tuned_loss.png)" in text and "### figures" in text
    for name in ("report_accuracy.png", "report_lap_time.png", "report_energy_drag.png"):
        assert (tmp_path / "reports" / "figures" / name).stat().st_size > 1000
    assert (tmp_path / "reports" / "tables" / "lap_Sakhir.csv").is_file()
    rom, laps = summary_tables(StudyResults.load(metrics))
    assert rom.row_count == 2 + 3 and laps.row_count == 3


def test_report_without_metrics_says_what_is_missing(tmp_path):
    text = write_report(tmp_path / "metrics", tmp_path / "reports").read_text()
    assert "No evaluation metrics found" in text and "No lap metrics found" in text


@pytest.mark.slow
def test_report_lists_contract_metrics_a_stage_did_not_write(tmp_path):
    metrics = _stage_metrics(tmp_path)
    write_json(metrics / "simulate" / "drs" / "Sakhir.json", {"lap_time_s": 70.0})
    text = write_report(metrics, tmp_path / "reports").read_text()
    assert "- simulate/drs/Sakhir: energy_drag_kj, energy_wing_drag_kj" in text
    assert "evaluate/" not in text.split("## Missing measurements")[1]


def test_malformed_metrics_file_is_named_with_its_line(tmp_path):
    bad = tmp_path / "evaluate" / "iteration2.json"
    bad.parent.mkdir()
    bad.write_text('{\n  "test_cl_mae": 0.1,\n  "test_cd_mae": \n}\n')
    with pytest.raises(MetricsFileError, match=r"iteration2.json:4: malformed metrics JSON"):
        read_metrics(bad)
    bad.write_text(json.dumps([1, 2]))
    with pytest.raises(MetricsFileError, match="must hold a JSON object"):
        StudyResults.load(tmp_path)


def test_timings_go_beside_the_results_and_come_back_merged(tmp_path):
    from aerorom.workflow.metrics_files import write_metrics

    path = tmp_path / "metrics" / "evaluate" / "iteration2.json"
    write_metrics(path, {"test_cl_mae": 0.004, "rom_query_us": 3.2, "speedup_vs_xfoil": 9000.0, "xfoil_query_ms": 30.0})
    assert json.loads(path.read_text()) == {"test_cl_mae": 0.004}  # what DVC diffs: no machine-dependent number
    assert set(json.loads((path.parent / "timing" / path.name).read_text())) == {
        "rom_query_us",
        "speedup_vs_xfoil",
        "xfoil_query_ms",
    }
    assert read_metrics(path) == {
        "test_cl_mae": 0.004,
        "rom_query_us": 3.2,
        "speedup_vs_xfoil": 9000.0,
        "xfoil_query_ms": 30.0,
    }
    assert StudyResults.load(tmp_path / "metrics").rom["iteration2"]["rom_query_us"] == 3.2


def _times(path: Path, stages: dict[str, tuple[float, str]]) -> Path:
    """A stage-time CSV written the way ``aerorom-repro`` writes it."""
    from aerorom.io import write_csv
    from aerorom.workflow.repro import StageTime, table

    return write_csv(path, table([StageTime(name, s, status) for name, (s, status) in stages.items()]), index=False)


BEFORE = {
    "train@wing_ensemble": (3100.0, "ran"),
    "distill": (1070.0, "ran"),
    "simulate@fixed-Sakhir": (18.0, "ran"),
    "throughput": (195.0, "ran"),
    "data": (0.0, "unchanged"),
}
AFTER = {
    "train@wing_ensemble": (120.0, "ran"),
    "distill": (50.0, "ran"),
    "simulate@fixed-Sakhir": (2.0, "ran"),
    "data": (0.0, "unchanged"),
    "reference": (9.0, "failed"),
}


@pytest.mark.slow
def test_the_stage_time_chart_is_written_and_referenced(tmp_path):
    reports = tmp_path / "reports"
    _times(reports / "pipeline_times.csv", AFTER)
    text = write_report(_stage_metrics(tmp_path), reports).read_text()
    assert "## Pipeline stage times" in text and "![stage times](figures/report_stage_times.png)" in text
    assert (reports / "figures" / "report_stage_times.png").stat().st_size > 1000
    assert "181 s of wall time, 181 s summed over the stages" in text and "4 stages ran, 1 unchanged" in text
    assert "Per stage" not in text  # no earlier run to compare with


@pytest.mark.slow
def test_before_after_table_has_a_row_per_stage_with_both_times_and_absent_stages_shown(tmp_path):
    reports = tmp_path / "reports"
    _times(reports / "pipeline_times.csv", AFTER)
    before = _times(tmp_path / "old_times.csv", BEFORE)  # given, not the default file
    text = write_report(_stage_metrics(tmp_path), reports, stage_times_before=before).read_text()
    table = pd.read_csv(reports / "tables" / "pipeline_times_before_after.csv").set_index("stage")
    assert set(table.index) == set(BEFORE) | set(AFTER)
    assert table.loc["train@wing_ensemble", ["before s", "after s", "change s"]].tolist() == [3100.0, 120.0, -2980.0]
    assert table.loc["throughput", "after status"] == "absent" and pd.isna(table.loc["throughput", "after s"])
    assert table.loc["reference", "before status"] == "absent" and table.loc["reference", "after status"] == "failed"
    assert "| throughput | 195 | — | — | ran | absent |" in text
    targets = pd.read_csv(reports / "tables" / "pipeline_time_targets.csv").set_index("stages")
    training = targets.loc["ROM training (train@*, distill)"]
    assert (training["before s"], training["after s"], training["met"]) == (4170.0, 170.0, "yes")
    laps = targets.loc["laps (sprint@*, simulate@*)"]
    assert (laps["after s"], laps["ran after"], laps["met"]) == (2.0, "1 of 1", "yes")
    total = targets.loc["dvc repro (every stage)"]
    assert (total["before s"], total["after s"], total["ran after"]) == (4383.0, 181.0, "4 of 5")


@pytest.mark.slow
def test_a_missing_or_malformed_stage_time_file_is_named(tmp_path):
    reports = tmp_path / "reports"
    with pytest.raises(FileNotFoundError, match="stage-time file not found: .*nope.csv"):
        write_report(_stage_metrics(tmp_path), reports, stage_times=tmp_path / "nope.csv")
    bad = tmp_path / "bad.csv"
    bad.write_text("stage,secs\ntrain@physics,3\n")
    with pytest.raises(ValueError, match=r"bad.csv: stage-time CSV lacks column\(s\) seconds, status"):
        write_report(_stage_metrics(tmp_path), reports, stage_times=bad)
    bad.write_text("stage,seconds,status\ntrain@physics,soon,ran\n")
    with pytest.raises(ValueError, match="bad.csv: stage time is not a number of seconds >= 0 for train@physics"):
        write_report(_stage_metrics(tmp_path), reports, stage_times=bad)


def test_a_flapped_sections_model_gets_its_own_part_with_the_bound_and_its_laps(tmp_path):
    """A model scored per angle band (a flapped section's) is not one of the source study's variants: it has its
    own part, with the issue's bound (1/7 of NeuralFoil xxxlarge above the band) and the laps with that wing."""
    metrics = _stage_metrics(tmp_path)
    bands = {"": 1.0, "_above_band": 0.7, "_attached": 1.2, "_band": 3.0}
    values = {}
    for prefix, scale in (("test", 0.01), ("physics_test", 0.3), ("neuralfoil_xxxlarge_test", 0.07)):
        for band, factor in bands.items():
            values |= {f"{prefix}{band}_cl_mae": scale * factor, f"{prefix}{band}_cd_mae": scale * factor / 10}
    write_json(metrics / "evaluate" / "s1223.json", values)
    laps = tmp_path / "reports" / "lap_compare_s1223" / "laps.md"
    laps.parent.mkdir(parents=True)
    laps.write_text("| track | controller | lap_time_s |\n|---|---|---|\n| Sakhir | oracle | 87.7 |\n")
    results = StudyResults.load(metrics)
    assert results.sections == ["s1223"] and "s1223" not in results.variants
    text = write_report(metrics, tmp_path / "reports").read_text()
    part = text.split("## The flapped section: `s1223`")[1]
    assert "| bound: 1/7 of NeuralFoil xxxlarge | — | — | 0.007 | 0.0007 |" in part  # 0.07 * 0.7 / 7
    assert "### Laps with the `s1223` rear wing" in part and "| Sakhir | oracle | 87.7 |" in part
    table = pd.read_csv(tmp_path / "reports" / "tables" / "section_s1223.csv")
    assert table.loc[0, "CL MAE alpha >= -2"] == pytest.approx(0.007)


def test_the_study_runs_mean_the_laps_over_the_tracks_every_experiment_drove(tmp_path, empty_store):
    """An experiment without a sprint lap (the S1223 wing's) does not make the others' means incomparable: every
    parent's lap mean is over the tracks all of them drove, each track's own figures beside it."""
    from mlflow.tracking import MlflowClient

    from aerorom.workflow.report.study_runs import ExperimentInfo, log_study
    from aerorom.workflow.tracking.config import TrackingConfig

    metrics = _stage_metrics(tmp_path)  # fixed, drs, iteration3 on Sakhir and the sprint
    write_json(metrics / "simulate" / "s1223_fixed" / "Sakhir.json", {"lap_time_s": 88.0, "energy_drag_kj": 600.0})
    info = {
        name: ExperimentInfo("x", "tuned", "fixed", decides_with_rom=False)
        for name in ("fixed", "drs", "iteration3", "s1223_fixed")
    }
    log_study(StudyResults.load(metrics), info, TrackingConfig(uri=f"sqlite:///{empty_store}"))
    client = MlflowClient(tracking_uri=f"sqlite:///{empty_store}")
    study = client.get_experiment_by_name("study")
    parents = {
        r.info.run_name: r for r in client.search_runs([study.experiment_id], filter_string="tags.track = 'all'")
    }
    fixed = parents["fixed"]
    assert fixed.data.params["mean_over"] == "Sakhir" and fixed.data.params["tracks"] == "sprint,Sakhir"
    assert fixed.data.metrics["lap_time_s"] == fixed.data.metrics["Sakhir/lap_time_s"] == 61.0
    assert fixed.data.metrics["sprint/lap_time_s"] == 71.0
    assert parents["s1223_fixed"].data.metrics["lap_time_s"] == 88.0


AA2026 = {"fixed": 90.0, "drs": 89.8, "two_mode": 89.6, "partial": 89.9, "predictive": 89.5, "oracle": 89.0}


def _laps_2026(metrics: Path, make_cfg, reports: Path) -> None:
    """The 2026 car's laps on Sakhir and Montreal as its lap stage writes them (two wings: a balance shift each),
    tabled by the real aerorom-compare as stage compare_2026 runs it."""
    from aerorom.apps.compare import run

    for track, extra in (("Sakhir", 0.0), ("Montreal", 2.0)):
        for i, (controller, lap) in enumerate(AA2026.items()):
            write_json(
                metrics / "simulate" / f"aa2026_{controller}" / f"{track}.json",
                {
                    "lap_time_s": lap + extra,
                    "energy_drag_kj": 600.0 - i,
                    "energy_wing_drag_kj": 60.0,
                    "aero_balance_shift_max_pct": 0.5 * i + extra,
                },
            )
    run(
        make_cfg(
            "+compare.laps={" + ",".join(f"{c}:aa2026_{c}" for c in AA2026) + "}",
            "compare.circuits=[Sakhir,Montreal]",
            f"compare.out_dir={reports / 'lap_compare_2026'}",
            f"compare.metrics_file={metrics / 'compare' / '2026.json'}",
        )
    )


def test_the_2026_active_aero_part_tables_each_circuit_and_shows_a_two_mode_lap(tmp_path, make_cfg):
    """With stage compare_2026's table the report has a 2026 part: every controller's rows per circuit (lap time,
    drag energy, balance shift, share of the oracle's gain), the mean shares and largest shifts and two_mode's
    Sakhir figure; before that stage has run there is no such part (and no error)."""
    metrics, reports = _stage_metrics(tmp_path), tmp_path / "reports"
    assert "2026 active aero" not in write_report(metrics, reports).read_text()
    _laps_2026(metrics, make_cfg, reports)
    figure = reports / "figures" / "simulate" / "aa2026_two_mode" / "Sakhir" / "active_aero.png"
    figure.parent.mkdir(parents=True)
    figure.write_bytes(b"\x89PNG")
    part = write_report(metrics, reports).read_text().split("## 2026 active aero (issue 27)")[1].split("\n## ")[0]
    # Sakhir's predictive row: 89.5 s, 0.5 s faster than fixed, 596 kJ, shift 2 pp, (90 - 89.5) / (90 - 89) = 50 %
    row = next(line for line in part.splitlines() if line.startswith("| Sakhir ") and "predictive" in line)
    assert [cell.strip() for cell in row.strip("|").split("|")][2:] == ["89.5", "-0.5", "596", "-4", "2", "50"]
    assert "| Sakhir   | partial" in part and "aero_balance_shift_max_pct" in part  # every controller's rows
    # the headline figures of metrics/compare/2026.json, in the table's order
    assert "the circuits: `drs` 20 %, `two_mode` 40 %, `partial` 10 %, `predictive` 50 %." in part
    assert "`partial` 3.5 pp" in part
    assert "![active aero](figures/simulate/aa2026_two_mode/Sakhir/active_aero.png)" in part


def test_the_2026_study_runs_carry_the_balance_shift(tmp_path, empty_store):
    """A two-wing car's study run has its laps' aero-balance shift beside lap time and drag energy."""
    from mlflow.tracking import MlflowClient

    from aerorom.workflow.report.study_runs import ExperimentInfo, log_study
    from aerorom.workflow.tracking.config import TrackingConfig

    metrics = tmp_path / "metrics"
    for track, shift in (("Sakhir", 1.0), ("Montreal", 3.0)):
        laps = {"lap_time_s": 90.0, "energy_drag_kj": 600.0, "aero_balance_shift_max_pct": shift}
        write_json(metrics / "simulate" / "aa2026_two_mode" / f"{track}.json", laps)
    info = {"aa2026_two_mode": ExperimentInfo("aa2026", "s1223", "two_mode", decides_with_rom=False)}
    log_study(StudyResults.load(metrics), info, TrackingConfig(uri=f"sqlite:///{empty_store}"))
    client = MlflowClient(tracking_uri=f"sqlite:///{empty_store}")
    runs = client.search_runs([client.get_experiment_by_name("study").experiment_id])
    parent = next(r for r in runs if r.data.tags["track"] == "all")
    assert parent.data.metrics["aero_balance_shift_max_pct"] == 2.0  # the mean over the two circuits
    assert parent.data.metrics["Montreal/aero_balance_shift_max_pct"] == 3.0


def test_an_experiments_selection_round_trips_beside_its_laps_and_a_malformed_one_is_named(tmp_path):
    from aerorom.apps import compose
    from aerorom.workflow.report.study_runs import SELECTION_FILE, ExperimentInfo

    info = ExperimentInfo.of(compose("experiment=iteration3"))
    assert info == ExperimentInfo("3", "iteration2", "objective", decides_with_rom=True)
    assert not ExperimentInfo.of(compose("experiment=drs")).decides_with_rom  # DRS asks no model
    info.save(tmp_path)
    assert ExperimentInfo.load(tmp_path) == info
    assert ExperimentInfo.load(tmp_path / "elsewhere") is None  # laps written before the file was
    (tmp_path / SELECTION_FILE).write_text("- iteration3\n")
    with pytest.raises(ValueError, match=f"{SELECTION_FILE}: malformed experiment selection"):
        ExperimentInfo.load(tmp_path)


def test_rerunning_rewrites_only_the_study_runs_of_experiments_whose_figures_changed(tmp_path, empty_store):
    """A lap that changed rewrites its experiment's parent and children; the other experiments' runs stay as they
    were (the same run ids), an experiment gone from the metrics loses its runs, and nothing is duplicated."""
    from mlflow.tracking import MlflowClient

    from aerorom.workflow.report.study_runs import ExperimentInfo, log_study
    from aerorom.workflow.tracking.config import TrackingConfig

    metrics = _stage_metrics(tmp_path)  # fixed, drs, iteration3 on Sakhir and the sprint
    info = {
        name: ExperimentInfo("x", "tuned", "fixed", decides_with_rom=False) for name in ("fixed", "drs", "iteration3")
    }
    tcfg = TrackingConfig(uri=f"sqlite:///{empty_store}")
    client = MlflowClient(tracking_uri=tcfg.uri)

    def study_runs() -> dict[str, str]:
        study = client.get_experiment_by_name("study")
        return {r.info.run_name: r.info.run_id for r in client.search_runs([study.experiment_id])}

    log_study(StudyResults.load(metrics), info, tcfg)
    first = study_runs()
    assert len(first) == 9  # a parent and two laps per experiment
    write_json(metrics / "simulate" / "drs" / "Sakhir.json", {"lap_time_s": 60.5, "energy_drag_kj": 500.0})
    log_study(StudyResults.load(metrics), info, tcfg)
    second = study_runs()
    assert set(second) == set(first)
    drs = {name for name in first if name.startswith("drs")}
    assert all(second[n] != first[n] for n in drs) and all(second[n] == first[n] for n in set(first) - drs)
    assert client.get_run(second["drs · Sakhir"]).data.metrics["lap_time_s"] == 60.5
    log_study(StudyResults.load(metrics), {k: v for k, v in info.items() if k != "iteration3"}, tcfg)
    assert set(study_runs()) == set(first) - {n for n in first if n.startswith("iteration3")}
