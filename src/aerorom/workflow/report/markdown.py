"""The study report: this run's measurements beside the source study's own tables.

Reads the stages' metrics files (``metrics/evaluate/<variant>.json``, ``metrics/simulate/<experiment>/<track>.json``),
builds the three comparisons the source study makes (accuracy per iteration: its Tables 1 and 3; speed against
XFOIL: Table 2; lap time and energy per wing strategy: Table 4, here for every track) and writes
``reports/report.md`` with its figures and CSV tables. :func:`summary_tables` gives the short terminal version.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from aerorom import io
from aerorom.workflow.metrics_files import read_metrics
from aerorom.workflow.report.figures import figure_accuracy, figure_vs_fixed
from aerorom.workflow.report.source_study import WING_TARGETS
from aerorom.workflow.report.stage_times import before_after_table, figure_stage_times, time_target_table
from aerorom.workflow.report.tables import (
    BALANCE_SHIFT,
    LAP_METRICS,
    ROM_METRICS,
    StudyResults,
    accuracy_table,
    fmt,
    lap_overview,
    lap_table,
    section_table,
    speed_table,
    target_table,
    wing_tables,
)
from aerorom.workflow.repro import read_table, wall_seconds


@dataclass
class ReportConfig:
    """Schema of the ``report`` node: the stage-time CSVs to draw (None: the default files, where they exist)."""

    stage_times: str | None = None
    stage_times_before: str | None = None


def markdown_table(frame: pd.DataFrame, index: bool = False) -> str:
    """A GitHub Markdown table (no extra dependency), NaN shown as an em dash."""
    frame = frame.reset_index() if index else frame
    header = "| " + " | ".join(str(c) for c in frame.columns) + " |"
    rule = "|" + "|".join("---" for _ in frame.columns) + "|"
    body = ["| " + " | ".join(fmt(v) for v in row) + " |" for row in frame.itertuples(index=False)]
    return "\n".join([header, rule, *body])


def section_lines(name: str, metrics: dict[str, float], metrics_dir: Path, reports_dir: Path) -> list[str]:
    """The report's part on a flapped section's model: its dataset, its accuracy per angle band beside its
    physics baseline and NeuralFoil (also written as ``tables/section_<name>.csv``), and the laps with that wing
    (``lap_compare_<name>/laps.md``, stage compare_section) where they exist."""
    tables_dir = reports_dir / "tables"
    table = section_table(metrics)
    io.write_csv(tables_dir / f"section_{name}.csv", table)
    data = metrics_dir / "prepare" / "section.json"
    counts = json.loads(data.read_text()) if data.exists() else {}
    split = "/".join(fmt(counts.get(f"points_{k}", math.nan)) for k in ("train", "val", "test"))
    return [
        f"## The flapped section: `{name}` (issue 26)",
        "",
        f"The Selig S1223 with a 25 % plain flap (XFOIL's GDES FLAP, hinge at x/c 0.75 on the camber line), flap "
        f"-10..25 deg, Re 1.5e5-2e6, alpha -8..20 deg: {fmt(counts.get('polars', math.nan))} polars, "
        f"{fmt(counts.get('points_all', math.nan))} points, train/val/test {split}. Test = whole polars of held-out "
        "flap angles (-2.5, 12.5 deg) and Reynolds numbers (3.04e5, 9.87e5). Below alpha -2 deg the lower surface "
        "separates and XFOIL's solution jumps from one flap angle to the next: that band is reported apart and "
        "weighs less in the fit (`model.separated_weight`). NeuralFoil is given the same flapped geometry "
        "(AeroSandbox's add_control_surface).",
        "",
        markdown_table(table),
        "",
        f"Single query (XFOIL cold / PI-ROM): {fmt(metrics.get('xfoil_query_ms', math.nan))} ms / "
        f"{fmt(metrics.get('rom_query_us', math.nan))} µs ({fmt(metrics.get('speedup_vs_xfoil', math.nan))}x).",
        "",
        *lap_lines(reports_dir / f"lap_compare_{name}", name),
    ]


def lap_lines(folder: Path, name: str) -> list[str]:
    """The laps with a flapped section's wing: lap time, drag energy and each controller's share of the oracle's
    gain over the fixed wing, per circuit."""
    table = folder / "laps.md"
    if not table.exists():
        return []
    return [
        f"### Laps with the `{name}` rear wing",
        "",
        f"The F1 car (`vehicle=f1`, `wing={name}`: the same whole-car drag and downforce areas at the fixed setting, "
        "alpha 5 deg and flap 10 deg) on the five circuits (QSS). `drs` opens the flap to its low-drag stop in the "
        f"zones; `predictive` moves alpha and the flap (faster actuator) deciding with `models/{name}`; `oracle` is "
        "the best attainable schedule under the same limits. The plant is the section's XFOIL table.",
        "",
        table.read_text(),
        "",
        f"![lap time]({folder.name}/lap_time_bars_laps.png)",
        "",
    ]


#: The 2026 car's laps table (stage compare_2026) and its headline figures, relative to reports/ and metrics/
ACTIVE_AERO_LAPS = "lap_compare_2026"
ACTIVE_AERO_METRICS = "compare/2026.json"


def active_aero_lines(metrics_dir: Path, reports_dir: Path) -> list[str]:
    """The report's part on the 2026 car's active aero: the laps table (lap time, drag energy, largest aero-balance
    shift and share of the oracle's gain per circuit and controller), each controller's mean share and largest
    shift (``metrics/compare/2026.json``) and two_mode's active-aero figure on the first circuit; nothing before
    stage compare_2026 has run."""
    folder = reports_dir / ACTIVE_AERO_LAPS
    if not (folder / "laps.csv").is_file():
        return []
    laps = pd.read_csv(folder / "laps.csv")
    lines = [
        "## 2026 active aero (issue 27)",
        "",
        "The 2026-style F1 car (`vehicle=f1_2026`) with a flapped front and a flapped rear wing, both the S1223 "
        "section (`wing=s1223`; the plant is its XFOIL table), on the five circuits (QSS). `fixed` holds both wings "
        "at Corner Mode; `drs` opens the rear flap only; `two_mode` puts both flaps at their low-drag stop inside "
        "the straight-mode zones found from the racing line (`partial`: the front flap only); `predictive` moves "
        "both flaps continuously within a balance band; `oracle` is the best attainable schedule. Balance shift: "
        "the largest change over the lap of the front's share of the car's downforce from its share with both wings "
        "at Corner Mode at the same airspeed [percentage points].",
        "",
        (folder / "laps.md").read_text(),
        "",
    ]
    means = read_metrics(metrics_dir / ACTIVE_AERO_METRICS) if (metrics_dir / ACTIVE_AERO_METRICS).is_file() else {}
    controllers = list(dict.fromkeys(laps["controller"]))  # the table's order
    for suffix, what, unit, left_out in (
        # fixed and the oracle are 0 and 100 % by definition
        ("_mean_gain_pct_of_oracle", "Mean share of the oracle's gain over the circuits", "%", ("fixed", "oracle")),
        (f"_{BALANCE_SHIFT}", "Largest balance shift on any circuit", "pp", ()),
    ):
        named = [
            f"`{c}` {fmt(means[c + suffix])} {unit}" for c in controllers if c + suffix in means and c not in left_out
        ]
        if named:
            lines += [f"{what}: " + ", ".join(named) + ".", ""]
    lines += [f"![lap time]({ACTIVE_AERO_LAPS}/lap_time_bars_laps.png)", ""]
    two_mode = laps[laps["controller"] == "two_mode"]
    if len(two_mode):
        row = two_mode.iloc[0]
        figure = Path("figures") / "simulate" / row["experiment"] / row["track"] / "active_aero.png"
        if (reports_dir / figure).is_file():
            lines += [
                f"`two_mode` on {row['track']}: speed, both flaps and the aero balance over the lap, the "
                "straight-mode zones shaded:",
                "",
                f"![active aero]({figure.as_posix()})",
                "",
            ]
    return lines


def write_report(
    metrics_dir: str | os.PathLike,
    reports_dir: str | os.PathLike,
    extra_figures: Iterable[str | os.PathLike] = (),
    stage_times: str | os.PathLike | None = None,
    stage_times_before: str | os.PathLike | None = None,
) -> Path:
    """Write ``<reports_dir>/report.md`` with figures and CSV tables; returns the report path.

    ``stage_times`` / ``stage_times_before``: a pipeline run's stage-time CSVs (``aerorom-repro``)
    for the pipeline-time section; by default ``<reports_dir>/pipeline_times.csv`` and ``pipeline_times_before.csv``
    where they exist (a file given explicitly must exist).
    """
    import matplotlib

    matplotlib.use("Agg")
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
        accuracy, speed = accuracy_table(results), speed_table(results)
        io.write_csv(tables_dir / "accuracy.csv", accuracy)
        _save_figure(figures_dir / "report_accuracy.png", figure_accuracy(results))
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
            markdown_table(speed),
            "",
            "One query = NACA 2412, Re 1e6, alpha 5 deg, averaged over repeated calls (ROM in µs, XFOIL in ms).",
            "",
        ]
        io.write_csv(tables_dir / "speed.csv", speed)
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
            _save_figure(figures_dir / name, figure_vs_fixed(results, metric, label, relative))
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
        targets = target_table(wing, WING_TARGETS)
        for size in ("xlarge", "xxxlarge"):
            targets[f"NeuralFoil {size}"] = [wing.get(f"neuralfoil_{size}_{k}", math.nan) for k in targets["metric"]]
        lines += [
            "## The wing model (what the lap deploys)",
            "",
            "Trained on the `wing` dataset (NACA m412, camber 0-6 % in 0.5 % steps, Re 1.5e5-2e6, alpha -8 to "
            "20 deg); tested on whole polars of held-out cambers (1.5, 3.5 %) and held-out Reynolds numbers "
            "(3.04e5, 9.87e5), interpolation the model never saw in training or selection. `value` is the deployed "
            "seed ensemble (its members evaluated as one stacked network); "
            "NeuralFoil is scored on the same points with XFOIL's own geometry.",
            "",
            markdown_table(targets),
            "",
        ]
        for by, frame in wing_tables(reports_dir).items():
            lines += [f"Per {by}:", "", markdown_table(frame), ""]
        lines += floor_lines(Path(metrics_dir) / "floor" / "wing.json")

    for name in results.sections:
        lines += section_lines(name, results.rom[name], Path(metrics_dir), reports_dir)
    lines += active_aero_lines(Path(metrics_dir), reports_dir)

    reference = reports_dir / "lap_reference" / "lap_reference.json"
    if reference.exists():
        lines += [
            "## The car against TUM's laptime-simulation",
            "",
            "The F1-like car (TUM's F1_Shanghai data, two axles) with a fixed wing on the racing lines of "
            "`shared/tracks`, against the lap times and cornering speeds of TUM's open-source simulator "
            "(`aerorom-reference`; no per-track tuning).",
            "",
            markdown_table(pd.DataFrame(json.loads(reference.read_text())["rows"])),
            "",
            "![reference](lap_reference/lap_reference.png)",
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

    if missing := missing_metrics(results):
        lines += ["## Missing measurements", "", *[f"- {where}: {', '.join(k)}" for where, k in missing.items()], ""]

    lines += stage_time_lines(*stage_time_files(reports_dir, stage_times, stage_times_before), figures_dir, tables_dir)

    figures = sorted({Path(f) for f in extra_figures})
    if figures:
        lines += ["## Stage figures", ""]
        for folder in sorted({p.parent for p in figures}):
            label = os.path.relpath(folder, figures_dir)
            lines += [f"### {'figures' if label == '.' else label}", ""]
            lines += [f"![{p.stem}]({os.path.relpath(p, reports_dir)})" for p in figures if p.parent == folder]
            lines += [""]
    return io.write_text(reports_dir / "report.md", "\n".join(lines))


def _save_figure(path: Path, fig: Any) -> None:
    import matplotlib.pyplot as plt

    # the report's figures are laid out by tight_layout already: bbox_inches="tight" would draw each twice
    io.save_figure(path, fig, bbox_inches=None)
    plt.close(fig)


def floor_lines(path: Path) -> list[str]:
    """The wing model beside interpolating the neighbouring polars (``aerorom-floor``), if measured."""
    if not path.is_file():
        return []
    from aerorom.rom.floor import floor_frame

    data = json.loads(path.read_text())
    frame = floor_frame(data).reset_index()
    return [
        "What the data allow: on the test points whose four neighbouring polars (same alpha, only polars it trained "
        "on) all converged, the model's mean absolute error beside interpolating those polars linearly and "
        "cubically, per angle-of-attack band (`aerorom-floor`). Where cubic is no better than "
        "linear, XFOIL's polar-to-polar scatter dominates; it alone is about cubic / 1.28, an error no smooth "
        f"model of these data goes below: estimated CL {fmt(data['scatter_floor_cl_mae'])}, "
        f"CD {fmt(data['scatter_floor_cd_mae'])} over these {data['points']} points (an upper bound where "
        "curvature remains, as in the attached band).",
        "",
        markdown_table(frame),
        "",
    ]


def stage_time_files(
    reports_dir: str | os.PathLike,
    stage_times: str | os.PathLike | None = None,
    stage_times_before: str | os.PathLike | None = None,
) -> tuple[Path | None, Path | None]:
    """The stage-time CSVs the report draws: each file given (which must exist), else the default file in
    ``reports_dir`` (``pipeline_times.csv``, ``pipeline_times_before.csv``) if it exists, else None."""
    out: list[Path | None] = []
    for given, default in ((stage_times, "pipeline_times.csv"), (stage_times_before, "pipeline_times_before.csv")):
        if given is not None and not Path(given).is_file():
            raise FileNotFoundError(f"stage-time file not found: {given}")
        path = Path(given) if given is not None else Path(reports_dir) / default
        out.append(path if path.is_file() else None)
    return out[0], out[1]


def stage_time_lines(
    after_path: Path | None, before_path: Path | None, figures_dir: Path, tables_dir: Path
) -> list[str]:
    """The pipeline's stage times: the bar chart, and with an earlier run's file the per-stage table before and
    after and the totals against the time targets (tables also as CSV); nothing without a timing file."""
    if after_path is None:
        return []
    after = read_table(after_path)
    before = read_table(before_path) if before_path is not None else None
    _save_figure(figures_dir / "report_stage_times.png", figure_stage_times(after, before))
    targets = time_target_table(after, before)
    io.write_csv(tables_dir / "pipeline_time_targets.csv", targets)
    ran = after[after["status"] != "unchanged"]
    lines = [
        "## Pipeline stage times",
        "",
        f"Wall time of each stage of the pipeline run recorded in `{after_path.name}` (`aerorom-repro`): "
        f"{wall_seconds(after):.0f} s of wall time, {float(after['seconds'].sum()):.0f} s summed over the stages "
        f"(side by side, they share the cores), {len(ran)} stages ran, {len(after) - len(ran)} unchanged"
        + (f"; outlined: the earlier run in `{before_path.name}`." if before_path is not None else "."),
        "",
        "![stage times](figures/report_stage_times.png)",
        "",
        markdown_table(targets),
        "",
    ]
    if before is not None and before_path is not None:
        table = before_after_table(before, after)
        io.write_csv(tables_dir / "pipeline_times_before_after.csv", table)
        lines += [f"Per stage, `{before_path.name}` against `{after_path.name}`:", "", markdown_table(table), ""]
    return lines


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
