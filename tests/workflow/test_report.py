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


def test_throughput_figures_land_in_their_columns(tmp_path):
    # shaped like benchmarks/rom_throughput.py writes them: one row per (model, dtype, batch size)
    rows = [
        {
            "variant": v,
            "dtype": dt,
            "batch": n,
            "cpu_us_per_query": base * scale / n**0.1,
            "us_per_query": base * scale / n**0.2,
            "roofline_us": 0.1 * base * scale,
            "flops_at_peak_gemm_us": 0.01 * base * scale,
            "peak_mb": 1.0 + n / 1e5,
        }
        for v, base in (("iteration2", 1.0), ("wing", 10.0))
        for dt, scale in (("float64", 1.0), ("float32", 0.5))
        for n in (1, 100, 10_000, 1_000_000)
    ]
    single = {
        v: {"single_query_cpu_us": s, "first_call": {"first_us": 2 * s}}
        for v, s in (("iteration2", 4.0), ("wing", 30.0))
    }
    reports = tmp_path / "reports"
    write_json(
        reports / "throughput" / "rom_throughput.json",
        {"rows": rows, "single": single, "machine": {"cores": 2, "load_before": [1.5]}},
    )
    text = write_report(_stage_metrics(tmp_path), reports).read_text()
    assert "## ROM batch throughput" in text and "load average 1.5" in text
    table = pd.read_csv(reports / "tables" / "throughput.csv").set_index("model")
    assert table.loc["wing", "single µs (CPU)"] == 30.0 and table.loc["iteration2", "first call µs"] == 8.0
    assert table.loc["wing", "float32 1e6 µs/q (CPU)"] == pytest.approx(10.0 * 0.5 / 1e6**0.1)
    assert table.loc["iteration2", "float64 1e4 µs/q (CPU)"] == pytest.approx(1.0 / 1e4**0.1)
    assert table.loc["wing", "peak MB"] == pytest.approx(11.0)  # the largest batch's
    assert table.loc["wing", "float32 1e4 µs/q (wall)"] == pytest.approx(10.0 * 0.5 / 1e4**0.2)
    assert table.loc["wing", "float32 roofline µs/q"] == pytest.approx(0.5)
    assert table.loc["iteration2", "float32 FLOPs at best GEMM µs/q"] == pytest.approx(0.005)
