"""The study report: this run's measurements beside the source study's own tables.

Reads the stages' metrics files (``metrics/evaluate/<variant>.json``, ``metrics/simulate/<experiment>/<track>.json``),
builds the three comparisons the source study makes (accuracy per iteration: its Tables 1 and 3; speed against
XFOIL: Table 2; lap time and energy per wing strategy: Table 4, here for every track) and writes
``reports/report.md`` with its figures and CSV tables. :func:`summary_tables` gives the short terminal version.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable
from pathlib import Path

import pandas as pd

from aerorom import io
from aerorom.workflow.report.figures import figure_accuracy, figure_vs_fixed
from aerorom.workflow.report.source_study import WING_TARGETS
from aerorom.workflow.report.tables import (
    LAP_METRICS,
    ROM_METRICS,
    StudyResults,
    accuracy_table,
    fmt,
    lap_overview,
    lap_table,
    speed_table,
    target_table,
    throughput_table,
    wing_tables,
)


def markdown_table(frame: pd.DataFrame, index: bool = False) -> str:
    """A GitHub Markdown table (no extra dependency), NaN shown as an em dash."""
    frame = frame.reset_index() if index else frame
    header = "| " + " | ".join(str(c) for c in frame.columns) + " |"
    rule = "|" + "|".join("---" for _ in frame.columns) + "|"
    body = ["| " + " | ".join(fmt(v) for v in row) + " |" for row in frame.itertuples(index=False)]
    return "\n".join([header, rule, *body])


def write_report(
    metrics_dir: str | os.PathLike, reports_dir: str | os.PathLike, extra_figures: Iterable[str | os.PathLike] = ()
) -> Path:
    """Write ``<reports_dir>/report.md`` with figures and CSV tables; returns the report path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    reports_dir = Path(reports_dir)
    figures_dir = reports_dir / "figures"
    tables_dir = reports_dir / "tables"
    results = StudyResults.load(metrics_dir)
    lines = [
        "# aerorom study report",
        "",
        "This run's measurements beside the source study's published figures. Source tables are from the "
        "paper in `shared/seed/paper.txt`; its lap figures are for its own synthetic track and its own "
        "(flawed) vehicle model, so compare trends across strategies, not absolute values.",
        "",
    ]

    lines += ["## ROM accuracy on the test split (source Tables 1 and 3)", ""]
    if results.variants:
        accuracy = accuracy_table(results)
        io.write_csv(tables_dir / "accuracy.csv", accuracy)
        fig = figure_accuracy(results)
        io.save_figure(figures_dir / "report_accuracy.png", fig)
        plt.close(fig)
        lines += [
            markdown_table(accuracy),
            "",
            "Test split: Re = 1e6, every airfoil (as in the source study). Source iteration 2 did not change "
            "CL, so its CL column repeats iteration 1.",
            "",
            "![accuracy](figures/report_accuracy.png)",
            "",
        ]
        lines += [
            "## Query speed against XFOIL (source Table 2)",
            "",
            markdown_table(speed_table(results)),
            "",
            "One query = NACA 2412, Re 1e6, alpha 5 deg, averaged over repeated calls (ROM in µs, XFOIL in ms).",
            "",
        ]
        io.write_csv(tables_dir / "speed.csv", speed_table(results))
    else:
        lines += ["_No evaluation metrics found (metrics/evaluate/*.json)._", ""]

    lines += ["## Lap time and energy per wing strategy (source Table 4)", ""]
    if results.lap:
        overview = lap_overview(results)
        io.write_csv(tables_dir / "lap_time_overview.csv", overview, index=True)
        lines += ["Lap time (s) per experiment and track:", "", markdown_table(overview, index=True), ""]
        for metric, label, name, relative in (
            ("lap_time_s", "lap time vs fixed (s)", "report_lap_time.png", False),
            ("energy_drag_kj", "drag energy vs fixed (%)", "report_energy_drag.png", True),
        ):
            fig = figure_vs_fixed(results, metric, label, relative)
            io.save_figure(figures_dir / name, fig)
            plt.close(fig)
            lines += [f"![{label}](figures/{name})", ""]
        for track in results.tracks:
            table = lap_table(results, track)
            io.write_csv(tables_dir / f"lap_{track}.csv", table)
            lines += [f"### {track}", "", markdown_table(table), ""]
        lines += [
            "`vs fixed s`: lap time minus the fixed wing's on the same track (negative = faster). "
            "`source energy_lost_kj` is the study's 'Energy Lost'; the closest quantity here is "
            "`energy_drag_kj` (all aerodynamic drag work over the lap).",
            "",
        ]
    else:
        lines += ["_No lap metrics found (metrics/simulate/<experiment>/<track>.json)._", ""]

    if "wing" in results.rom:
        wing = results.rom["wing"]
        nf_row = {
            f"NeuralFoil {size}": {k: wing.get(f"neuralfoil_{size}_{k}", math.nan) for k in WING_TARGETS}
            for size in ("xlarge", "xxxlarge")
        }
        targets = target_table(wing, WING_TARGETS)
        if "wing_ensemble" in results.rom:  # the seed ensemble the deployed network was distilled from
            teacher = results.rom["wing_ensemble"]
            targets["seed ensemble (teacher)"] = [teacher.get(k, math.nan) for k in targets["metric"]]
        for label, values in nf_row.items():
            targets[label] = [values[k] for k in targets["metric"]]
        lines += [
            "## The wing model (what the lap deploys)",
            "",
            "Trained on the `wing` dataset (NACA m412, camber 0-6 % in 0.5 % steps, Re 1.5e5-2e6, alpha -8 to "
            "20 deg); tested on whole polars of held-out cambers (1.5, 3.5 %) and held-out Reynolds numbers "
            "(3.04e5, 9.87e5), interpolation the model never saw in training or selection. `value` is the deployed "
            "network, distilled from the five-seed ensemble beside it (one network's cost); NeuralFoil is scored "
            "on the same points with XFOIL's own geometry.",
            "",
            markdown_table(targets),
            "",
        ]
        for by, frame in wing_tables(reports_dir).items():
            lines += [f"Per {by}:", "", markdown_table(frame), ""]
        lines += floor_lines(Path(metrics_dir) / "floor" / "wing.json")

    reference = reports_dir / "lap_reference" / "lap_reference.json"
    if reference.exists():
        import json

        data = json.loads(reference.read_text())
        lines += [
            "## The car against TUM's laptime-simulation",
            "",
            "The F1-like car (TUM's F1_Shanghai data, two axles) with a fixed wing on the racing lines of "
            "`shared/tracks`, against the lap times and cornering speeds of TUM's open-source simulator "
            "(`benchmarks/lap_reference.py`; no per-track tuning).",
            "",
            markdown_table(pd.DataFrame(data["rows"])),
            "",
            "![reference](lap_reference/lap_reference.png)",
            "",
        ]

    throughput = reports_dir / "throughput" / "rom_throughput.json"
    if throughput.exists():
        import json

        data = json.loads(throughput.read_text())
        machine = data.get("machine", {})
        table = throughput_table(data)
        io.write_csv(tables_dir / "throughput.csv", table)
        lines += [
            "## ROM batch throughput",
            "",
            f"`benchmarks/rom_throughput.py` on {machine.get('cores', '?')} cores (load average "
            f"{fmt(float((machine.get('load_before') or [math.nan])[0]))} at the start: CPU time per query is the "
            "figure that holds on a shared machine). Targets: batch <= 0.3 µs per query, single query <= 3 µs, "
            "under 200 MB for 1e6 queries. `predict()` is float64; float32 is the opt-in fast path "
            "(`StackedForward.astype`), within 1e-5 of float64.",
            "",
            markdown_table(table),
            "",
            "![throughput](throughput/rom_throughput.png)",
            "",
        ]

    compare_md = reports_dir / "lap_compare" / "compare_qss.md"
    if compare_md.exists():
        lines += [
            "## Every controller against fixed and DRS, deciding with the ROM and with XFOIL",
            "",
            "QSS laps (sprint: default car; circuits: F1-like car on racing lines). `aero` is what the "
            "controller decides with; the plant is always the XFOIL table. `rom_minus_table_s` is the lap-time "
            "cost of having the PI-ROM instead of XFOIL in the loop.",
            "",
            compare_md.read_text(),
            "",
            "![lap time](lap_compare/lap_time_bars_qss.png)",
            "",
            "![drag energy](lap_compare/energy_bars_qss.png)",
            "",
        ]

    missing = missing_metrics(results)
    if missing:
        lines += [
            "## Missing measurements",
            "",
            *[f"- {where}: {', '.join(keys)}" for where, keys in missing.items()],
            "",
        ]

    figures = sorted({Path(f) for f in extra_figures})
    if figures:
        lines += ["## Stage figures", ""]
        for folder in sorted({p.parent for p in figures}):
            label = os.path.relpath(folder, figures_dir)
            lines += [f"### {'figures' if label == '.' else label}", ""]
            lines += [f"![{p.stem}]({os.path.relpath(p, reports_dir)})" for p in figures if p.parent == folder]
            lines += [""]
    return io.write_text(reports_dir / "report.md", "\n".join(lines))


def floor_lines(path: Path) -> list[str]:
    """The wing model beside interpolating the neighbouring polars (benchmarks/rom_data_floor.py), if measured."""
    if not path.is_file():
        return []
    import json

    data = json.loads(path.read_text())
    frame = pd.DataFrame(data["bands"]).T

    # bands in alpha order (the JSON's keys are sorted as text), the whole set last
    def left_edge(band: str) -> float:
        return math.inf if band == "all" else float(band.split("(")[1].split(",")[0])

    frame = frame.loc[sorted(frame.index, key=left_edge)]
    frame.index.name = "band"
    columns = ["n", "rom_cl", "linear_cl", "cubic_cl", "rom_cd", "linear_cd", "cubic_cd"]
    frame = frame[[c for c in columns if c in frame.columns]].reset_index()
    return [
        "What the data allow: on the test points whose four neighbouring polars (same alpha, only polars it trained "
        "on) all converged, the model's mean absolute error beside interpolating those polars linearly and "
        "cubically, per angle-of-attack band (`benchmarks/rom_data_floor.py`). Where cubic is no better than "
        "linear, XFOIL's polar-to-polar scatter dominates; it alone is about cubic / 1.28, an error no smooth "
        f"model of these data goes below: estimated CL {fmt(data['scatter_floor_cl_mae'])}, "
        f"CD {fmt(data['scatter_floor_cd_mae'])} over these {data['points']} points (an upper bound where "
        "curvature remains, as in the attached band).",
        "",
        markdown_table(frame),
        "",
    ]


def missing_metrics(results: StudyResults) -> dict[str, list[str]]:
    """Contract metrics a stage did not write ({"evaluate/tuned": [...], "simulate/drs/sprint": [...]})."""
    out = {}
    for variant, metrics in results.rom.items():
        if lost := [k for k in ROM_METRICS if k not in metrics]:
            out[f"evaluate/{variant}"] = lost
    for (experiment, track), metrics in results.lap.items():
        if lost := [k for k in LAP_METRICS if k not in metrics]:
            out[f"simulate/{experiment}/{track}"] = lost
    return out
