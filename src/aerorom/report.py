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
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from aerorom import io

# The source study's published figures (Tables 1-4 of the paper); its Table 4 track is its own synthetic one.
SOURCE_ACCURACY = {  # (iteration, coefficient) -> metrics; iteration 2 left CL unchanged ("no different")
    ("iteration1", "cl"): {"mae": 0.0298, "r2": 0.9959, "nmape": 1.370},
    ("iteration1", "cd"): {"mae": 0.0046, "r2": 0.5583, "nmape": 11.810},
    ("iteration2", "cd"): {"mae": 0.0034, "r2": 0.7467, "nmape": 8.730},
}
SOURCE_SPEED = {"xfoil_query_ms": 2.4081, "rom_query_us": 90.6, "speedup_vs_xfoil": 26.58}
SOURCE_LAP = {  # experiment -> (lap time s, energy lost kJ)
    "fixed": (19.44, 7.77),
    "iteration1": (10.84, 161.90),
    "iteration2": (10.68, 20.65),
    "iteration3": (18.24, 2.16),
}
ROM_METRICS = ("test_cl_mae", "test_cd_mae", "test_cl_nmape", "test_cd_nmape", "test_cl_r2", "test_cd_r2",
               "rom_query_us", "xfoil_query_ms", "speedup_vs_xfoil")
LAP_METRICS = ("lap_time_s", "energy_drag_kj", "energy_wing_drag_kj", "energy_propulsive_kj", "v_max_kmh",
               "controller_step_p99_ms", "rom_out_of_envelope_frac")
VARIANT_ORDER = ("physics", "iteration1", "iteration2", "tuned")
EXPERIMENT_ORDER = ("fixed", "drs", "iteration1", "iteration2", "iteration3", "iteration4")


class MetricsFileError(ValueError):
    """A metrics file is unreadable or malformed; the message names the file (and line)."""


def read_metrics(path: str | os.PathLike) -> dict[str, float]:
    """One stage's flat metrics JSON; non-numeric entries are dropped (a report shows numbers only)."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise MetricsFileError(f"{path}:{exc.lineno}: malformed metrics JSON: {exc.msg}") from None
    if not isinstance(data, dict):
        raise MetricsFileError(f"{path}:1: metrics file must hold a JSON object, got {type(data).__name__}")
    return {k: float(v) for k, v in data.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}


def _ordered(names: Iterable[str], order: tuple[str, ...]) -> list[str]:
    names = set(names)
    return [n for n in order if n in names] + sorted(names - set(order))


@dataclass
class StudyResults:
    """Every metrics file of one pipeline run, keyed the way the tables need them."""

    rom: dict[str, dict[str, float]] = field(default_factory=dict)  # variant -> evaluate metrics
    lap: dict[tuple[str, str], dict[str, float]] = field(default_factory=dict)  # (experiment, track) -> metrics

    @classmethod
    def load(cls, metrics_dir: str | os.PathLike) -> "StudyResults":
        metrics_dir = Path(metrics_dir)
        rom = {p.stem: read_metrics(p) for p in sorted((metrics_dir / "evaluate").glob("*.json"))}
        lap = {(p.parent.name, p.stem): read_metrics(p) for p in sorted((metrics_dir / "simulate").glob("*/*.json"))}
        return cls(rom=rom, lap=lap)

    @property
    def variants(self) -> list[str]:
        return _ordered(self.rom, VARIANT_ORDER)

    @property
    def experiments(self) -> list[str]:
        return _ordered({e for e, _ in self.lap}, EXPERIMENT_ORDER)

    @property
    def tracks(self) -> list[str]:
        names = {t for _, t in self.lap}
        return (["sprint"] if "sprint" in names else []) + sorted(names - {"sprint"})


# --------------------------------------------------------------------------------------------------------------
# tables


def source_accuracy(iteration: str, coef: str) -> dict[str, float]:
    """The source study's test metrics; its iteration 2 reused iteration 1's CL branch."""
    return SOURCE_ACCURACY.get((iteration, coef)) or SOURCE_ACCURACY[("iteration1", coef)]


def accuracy_table(results: StudyResults) -> pd.DataFrame:
    """Tables 1 + 3: MAE, R2 and range-normalised MAPE of CL and CD on the test split, source vs this run."""
    rows = []
    for coef, label in (("cl", "lift CL"), ("cd", "drag CD")):
        for metric, name in (("mae", "MAE"), ("r2", "R2"), ("nmape", "range-normalised MAPE (%)")):
            row = {"coefficient": label, "metric": name}
            for iteration in ("iteration1", "iteration2"):
                row[f"source {iteration}"] = source_accuracy(iteration, coef)[metric]
            for variant in results.variants:
                row[variant] = results.rom[variant].get(f"test_{coef}_{metric}", math.nan)
            rows.append(row)
    return pd.DataFrame(rows)


def speed_table(results: StudyResults) -> pd.DataFrame:
    """Table 2: one-query times of XFOIL and the PI-ROM and the speedup, source vs each variant here."""
    rows = [{"model": "source study PI-ROM", **SOURCE_SPEED}]
    for variant in results.variants:
        metrics = results.rom[variant]
        rows.append({"model": variant, **{k: metrics.get(k, math.nan) for k in SOURCE_SPEED}})
    return pd.DataFrame(rows, columns=["model", *SOURCE_SPEED])


def lap_table(results: StudyResults, track: str) -> pd.DataFrame:
    """Table 4 for one track: lap time and energies per wing strategy, with the source study's figures beside."""
    rows = []
    fixed_lap = results.lap.get(("fixed", track), {}).get("lap_time_s", math.nan)
    for experiment in results.experiments:
        metrics = results.lap.get((experiment, track))
        if metrics is None:
            continue
        # the study's own track was a synthetic sprint: its figures sit beside the sprint only
        source = SOURCE_LAP.get(experiment, (math.nan, math.nan)) if track == "sprint" else (math.nan, math.nan)
        lap_time = metrics.get("lap_time_s", math.nan)
        rows.append({"experiment": experiment, **{k: metrics.get(k, math.nan) for k in LAP_METRICS},
                     "vs fixed s": lap_time - fixed_lap,
                     "source lap_time_s": source[0], "source energy_lost_kj": source[1]})
    columns = ["experiment", *LAP_METRICS, "vs fixed s", "source lap_time_s", "source energy_lost_kj"]
    return pd.DataFrame(rows, columns=columns)


def lap_overview(results: StudyResults) -> pd.DataFrame:
    """Lap time per experiment (rows) and track (columns): the one-glance comparison."""
    data = {track: {e: results.lap[(e, track)].get("lap_time_s", math.nan)
                    for e in results.experiments if (e, track) in results.lap} for track in results.tracks}
    return pd.DataFrame(data).reindex(results.experiments).rename_axis("experiment")


# --------------------------------------------------------------------------------------------------------------
# figures


def _figure_accuracy(results: StudyResults):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.5))
    for ax, coef in zip(axes, ("cl", "cd")):
        names = ["source it.1", "source it.2"] + results.variants
        values = [source_accuracy("iteration1", coef)["nmape"], source_accuracy("iteration2", coef)["nmape"]]
        values += [results.rom[v].get(f"test_{coef}_nmape", math.nan) for v in results.variants]
        ax.bar(names, values, color=["0.6", "0.6"] + ["C0"] * len(results.variants))
        ax.axhline(10.0, color="C3", lw=1, ls="--", label="study criterion 10 %")
        ax.set_title(f"test {coef.upper()} range-normalised MAPE")
        ax.set_ylabel("%")
        ax.tick_params(axis="x", rotation=30)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def _figure_vs_fixed(results: StudyResults, metric: str, label: str, relative: bool):
    """Each strategy's difference from the fixed wing per track: absolute laps hide 0.1 s in 100 s."""
    import matplotlib.pyplot as plt
    import numpy as np

    tracks = [t for t in results.tracks if ("fixed", t) in results.lap]
    experiments = [e for e in results.experiments if e != "fixed"]
    fig, ax = plt.subplots(figsize=(max(6, 1.3 * len(tracks) + 2), 3.8))
    width = 0.8 / max(1, len(experiments))
    for i, experiment in enumerate(experiments):
        values = []
        for track in tracks:
            base = results.lap[("fixed", track)].get(metric, math.nan)
            value = results.lap.get((experiment, track), {}).get(metric, math.nan) - base
            values.append(100.0 * value / base if relative else value)
        ax.bar(np.arange(len(tracks)) + i * width, values, width, label=experiment)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xticks(np.arange(len(tracks)) + width * (len(experiments) - 1) / 2, tracks, rotation=30)
    ax.set_ylabel(label)
    ax.set_title("difference from the fixed wing (negative = better)")
    ax.legend(fontsize=8, ncol=3)
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------------------------------------------
# Markdown


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        if math.isnan(value):
            return "—"
        return f"{value:.4g}" if abs(value) < 1e5 else f"{value:.3e}"
    return str(value)


def markdown_table(frame: pd.DataFrame, index: bool = False) -> str:
    """A GitHub Markdown table (no extra dependency), NaN shown as an em dash."""
    frame = frame.reset_index() if index else frame
    header = "| " + " | ".join(str(c) for c in frame.columns) + " |"
    rule = "|" + "|".join("---" for _ in frame.columns) + "|"
    body = ["| " + " | ".join(_fmt(v) for v in row) + " |" for row in frame.itertuples(index=False)]
    return "\n".join([header, rule, *body])


def write_report(metrics_dir: str | os.PathLike, reports_dir: str | os.PathLike,
                 extra_figures: Iterable[str | os.PathLike] = ()) -> Path:
    """Write ``<reports_dir>/report.md`` with figures and CSV tables; returns the report path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    reports_dir = Path(reports_dir)
    figures_dir = reports_dir / "figures"
    tables_dir = reports_dir / "tables"
    results = StudyResults.load(metrics_dir)
    lines = ["# aerorom study report", "",
             "This run's measurements beside the source study's published figures. Source tables are from the "
             "paper in `shared/seed/paper.txt`; its lap figures are for its own synthetic track and its own "
             "(flawed) vehicle model, so compare trends across strategies, not absolute values.", ""]

    lines += ["## ROM accuracy on the test split (source Tables 1 and 3)", ""]
    if results.variants:
        accuracy = accuracy_table(results)
        io.write_csv(tables_dir / "accuracy.csv", accuracy)
        fig = _figure_accuracy(results)
        io.save_figure(figures_dir / "report_accuracy.png", fig)
        plt.close(fig)
        lines += [markdown_table(accuracy), "",
                  "Test split: Re = 1e6, every airfoil (as in the source study). Source iteration 2 did not change "
                  "CL, so its CL column repeats iteration 1.", "", "![accuracy](figures/report_accuracy.png)", ""]
        lines += ["## Query speed against XFOIL (source Table 2)", "", markdown_table(speed_table(results)), "",
                  "One query = NACA 2412, Re 1e6, alpha 5 deg, averaged over repeated calls (ROM in µs, XFOIL in ms).",
                  ""]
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
                ("energy_drag_kj", "drag energy vs fixed (%)", "report_energy_drag.png", True)):
            fig = _figure_vs_fixed(results, metric, label, relative)
            io.save_figure(figures_dir / name, fig)
            plt.close(fig)
            lines += [f"![{label}](figures/{name})", ""]
        for track in results.tracks:
            table = lap_table(results, track)
            io.write_csv(tables_dir / f"lap_{track}.csv", table)
            lines += [f"### {track}", "", markdown_table(table), ""]
        lines += ["`vs fixed s`: lap time minus the fixed wing's on the same track (negative = faster). "
                  "`source energy_lost_kj` is the study's 'Energy Lost'; the closest quantity here is "
                  "`energy_drag_kj` (all aerodynamic drag work over the lap).", ""]
    else:
        lines += ["_No lap metrics found (metrics/simulate/<experiment>/<track>.json)._", ""]

    compare_md = reports_dir / "lap_compare" / "compare_qss.md"
    if compare_md.exists():
        lines += ["## Every controller against fixed and DRS, deciding with the ROM and with XFOIL", "",
                  "QSS laps (sprint: default car; circuits: F1-like car on racing lines). `aero` is what the "
                  "controller decides with; the plant is always the XFOIL table. `rom_minus_table_s` is the lap-time "
                  "cost of having the PI-ROM instead of XFOIL in the loop.", "", compare_md.read_text(), "",
                  "![lap time](lap_compare/lap_time_bars_qss.png)", "", "![drag energy](lap_compare/energy_bars_qss.png)",
                  ""]

    missing = missing_metrics(results)
    if missing:
        lines += ["## Missing measurements", "", *[f"- {where}: {', '.join(keys)}" for where, keys in missing.items()],
                  ""]

    figures = sorted({Path(f) for f in extra_figures})
    if figures:
        lines += ["## Stage figures", ""]
        for folder in sorted({p.parent for p in figures}):
            label = os.path.relpath(folder, figures_dir)
            lines += [f"### {'figures' if label == '.' else label}", ""]
            lines += [f"![{p.stem}]({os.path.relpath(p, reports_dir)})" for p in figures if p.parent == folder]
            lines += [""]
    return io.write_text(reports_dir / "report.md", "\n".join(lines))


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


def summary_tables(results: StudyResults) -> list[Any]:
    """Rich tables for the terminal: ROM accuracy and speed per variant, mean lap figures per experiment."""
    from rich.table import Table

    rom = Table(title="PI-ROM on the test split (source: Tables 1-3)")
    for column in ("model", "CL nMAPE %", "CD nMAPE %", "CD R2", "speedup vs XFOIL"):
        rom.add_column(column, justify="left" if column == "model" else "right")
    for iteration in ("iteration1", "iteration2"):
        cl, cd = source_accuracy(iteration, "cl"), source_accuracy(iteration, "cd")
        rom.add_row(f"source {iteration}", _fmt(cl["nmape"]), _fmt(cd["nmape"]), _fmt(cd["r2"]),
                    _fmt(SOURCE_SPEED["speedup_vs_xfoil"]), style="dim")
    for variant in results.variants:
        m = results.rom[variant]
        rom.add_row(variant, *(_fmt(m.get(k, math.nan)) for k in
                               ("test_cl_nmape", "test_cd_nmape", "test_cd_r2", "speedup_vs_xfoil")))

    circuits = [t for t in results.tracks if t != "sprint"]
    laps = Table(title=f"Laps: sprint vs source Table 4; {len(circuits)} circuits: mean lap time vs fixed")
    for column in ("experiment", "sprint s", "sprint drag kJ", "source s", "source kJ", "circuits vs fixed s"):
        laps.add_column(column, justify="left" if column == "experiment" else "right")
    for experiment in results.experiments:
        sprint = results.lap.get((experiment, "sprint"), {})
        gains = [results.lap[(experiment, t)]["lap_time_s"] - results.lap[("fixed", t)]["lap_time_s"]
                 for t in circuits if (experiment, t) in results.lap and ("fixed", t) in results.lap]
        source = SOURCE_LAP.get(experiment, (math.nan, math.nan))
        laps.add_row(experiment, _fmt(sprint.get("lap_time_s", math.nan)), _fmt(sprint.get("energy_drag_kj", math.nan)),
                     _fmt(source[0]), _fmt(source[1]), _fmt(sum(gains) / len(gains) if gains else math.nan))
    return [rom, laps]


def metrics_mapping(results: StudyResults) -> Mapping[str, float]:
    """Flat headline numbers for the report run's MLflow metrics (mean over tracks per experiment)."""
    out: dict[str, float] = {}
    for variant, metrics in results.rom.items():
        for key in ("test_cl_nmape", "test_cd_nmape", "speedup_vs_xfoil"):
            if key in metrics:
                out[f"{variant}.{key}"] = metrics[key]
    for experiment in results.experiments:
        laps = [m["lap_time_s"] for (e, _), m in results.lap.items() if e == experiment and "lap_time_s" in m]
        if laps:
            out[f"{experiment}.mean_lap_time_s"] = sum(laps) / len(laps)
    return out


def main(argv: list[str] | None = None) -> None:
    """``python -m aerorom.report``: print the summary table of the metrics files (no files written)."""
    import argparse

    from rich.console import Console

    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("--metrics-dir", default="metrics", help="folder holding evaluate/ and simulate/ metrics")
    args = parser.parse_args(argv)
    console = Console()
    for table in summary_tables(StudyResults.load(args.metrics_dir)):
        console.print(table)


if __name__ == "__main__":
    main()
