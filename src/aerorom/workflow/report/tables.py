"""The study's results as tables: every stage's metrics files, keyed per variant and per lap, beside the source."""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from aerorom.workflow.metrics_files import read_metrics
from aerorom.workflow.report.source_study import PAPER, SOURCE_LAP, SOURCE_SPEED, TARGETS, source_accuracy

ROM_METRICS = (
    "test_cl_mae",
    "test_cd_mae",
    "test_cl_nmape",
    "test_cd_nmape",
    "test_cl_r2",
    "test_cd_r2",
    "rom_query_us",
    "xfoil_query_ms",
    "speedup_vs_xfoil",
)
LAP_METRICS = (
    "lap_time_s",
    "energy_drag_kj",
    "energy_wing_drag_kj",
    "energy_propulsive_kj",
    "v_max_kmh",
    "controller_step_p99_ms",
    "rom_out_of_envelope_frac",
)
#: A two-wing car's lap (vehicle=f1_2026) also measures this (no contract metric: single-wing laps lack it)
BALANCE_SHIFT = "aero_balance_shift_max_pct"
VARIANT_ORDER = ("physics", "iteration1", "iteration2", "tuned")
EXPERIMENT_ORDER = ("fixed", "drs", "iteration1", "iteration2", "iteration3", "iteration4")


def _ordered(names: Iterable[str], order: tuple[str, ...]) -> list[str]:
    names = set(names)
    return [n for n in order if n in names] + sorted(names - set(order))


@dataclass
class StudyResults:
    """Every metrics file of one pipeline run, keyed the way the tables need them."""

    rom: dict[str, dict[str, float]] = field(default_factory=dict)  # variant -> evaluate metrics
    lap: dict[tuple[str, str], dict[str, float]] = field(default_factory=dict)  # (experiment, track) -> metrics

    @classmethod
    def load(cls, metrics_dir: str | os.PathLike) -> StudyResults:
        metrics_dir = Path(metrics_dir)
        rom = {p.stem: read_metrics(p) for p in sorted((metrics_dir / "evaluate").glob("*.json"))}
        lap = {(p.parent.name, p.stem): read_metrics(p) for p in sorted((metrics_dir / "simulate").glob("*/*.json"))}
        return cls(rom=rom, lap=lap)

    @property
    def variants(self) -> list[str]:
        """The NACA family's models (the source study's tables); a flapped section's are :attr:`sections`."""
        return _ordered(set(self.rom) - set(self.sections), VARIANT_ORDER)

    @property
    def sections(self) -> list[str]:
        """The flapped sections' models: their evaluation scores the angle bands (``test_band_*``)."""
        return sorted(v for v, m in self.rom.items() if "test_band_cl_mae" in m)

    @property
    def experiments(self) -> list[str]:
        return _ordered({e for e, _ in self.lap}, EXPERIMENT_ORDER)

    @property
    def tracks(self) -> list[str]:
        names = {t for _, t in self.lap}
        return (["sprint"] if "sprint" in names else []) + sorted(names - {"sprint"})


# --------------------------------------------------------------------------------------------------------------
# tables


def accuracy_table(results: StudyResults) -> pd.DataFrame:
    """Tables 1 + 3: MAE, R2 and range-normalised MAPE of CL and CD on the test split, source vs this run."""
    rows = []
    for coef, label in (("cl", "lift CL"), ("cd", "drag CD")):
        for metric, name in (("mae", "MAE"), ("r2", "R2"), ("nmape", "range-normalised MAPE (%)")):
            row: dict[str, object] = {"coefficient": label, "metric": name}
            for iteration in ("iteration1", "iteration2"):
                row[f"source {iteration}"] = source_accuracy(iteration, coef)[metric]
            for variant in results.variants:
                row[variant] = results.rom[variant].get(f"test_{coef}_{metric}", math.nan)
            rows.append(row)
    return pd.DataFrame(rows)


#: A flapped section's accuracy table: who is scored (its metrics' prefix) and the angle bands (evaluation.band_masks).
SECTION_MODELS = {
    "PI-ROM": "test",
    "physics baseline": "physics_test",
    "NeuralFoil xxxlarge": "neuralfoil_xxxlarge_test",
    "NeuralFoil xlarge": "neuralfoil_xlarge_test",
}
SECTION_BANDS = {"all": "", "alpha >= -2": "_above_band", "alpha -5..10": "_attached", "alpha < -2": "_band"}
#: The issue's bound: the PI-ROM's MAE at most this share of NeuralFoil xxxlarge's (alpha >= -2 deg).
SECTION_TARGET_SHARE = 1 / 7


def section_table(metrics: dict[str, float]) -> pd.DataFrame:
    """CL and CD MAE of a flapped section's model, its physics baseline and NeuralFoil per angle band, and the
    issue's bound (1/7 of NeuralFoil xxxlarge's above the separated band)."""
    rows = []
    for model, prefix in SECTION_MODELS.items():
        row: dict[str, object] = {"model": model}
        for band, suffix in SECTION_BANDS.items():
            for coef in ("cl", "cd"):
                row[f"{coef.upper()} MAE {band}"] = metrics.get(f"{prefix}{suffix}_{coef}_mae", math.nan)
        rows.append(row)
    nf = rows[2]
    bound: dict[str, object] = {"model": "bound: 1/7 of NeuralFoil xxxlarge"}
    for coef in ("CL", "CD"):
        bound[f"{coef} MAE alpha >= -2"] = float(nf[f"{coef} MAE alpha >= -2"]) * SECTION_TARGET_SHARE  # type: ignore[arg-type]
    return pd.DataFrame([*rows, bound], columns=list(rows[0]))


def section_targets(metrics: dict[str, float]) -> dict[str, tuple[float, str]]:
    """The issue's targets of a flapped section's model: CL and CD MAE above the separated band at most
    :data:`SECTION_TARGET_SHARE` of NeuralFoil xxxlarge's on the same points, and the ROM's speed."""
    nf = SECTION_MODELS["NeuralFoil xxxlarge"]
    targets = {
        f"test_above_band_{c}_mae": (metrics.get(f"{nf}_above_band_{c}_mae", math.nan) * SECTION_TARGET_SHARE, "max")
        for c in ("cl", "cd")
    }
    return {**targets, "grid_cd_nonpositive": (0.0, "max"), "speedup_vs_xfoil": (1000.0, "min")}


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
        rows.append(
            {
                "experiment": experiment,
                **{k: metrics.get(k, math.nan) for k in LAP_METRICS},
                "vs fixed s": lap_time - fixed_lap,
                "source lap_time_s": source[0],
                "source energy_lost_kj": source[1],
            }
        )
    columns = ["experiment", *LAP_METRICS, "vs fixed s", "source lap_time_s", "source energy_lost_kj"]
    return pd.DataFrame(rows, columns=columns)


def lap_overview(results: StudyResults) -> pd.DataFrame:
    """Lap time per experiment (rows) and track (columns): the one-glance comparison."""
    data = {
        track: {
            e: results.lap[(e, track)].get("lap_time_s", math.nan)
            for e in results.experiments
            if (e, track) in results.lap
        }
        for track in results.tracks
    }
    return pd.DataFrame(data).reindex(results.experiments).rename_axis("experiment")


def wing_tables(reports_dir: str | os.PathLike) -> dict[str, pd.DataFrame]:
    """The wing model's comparison with NeuralFoil per camber and per Re (written by its evaluate stage)."""
    folder = Path(reports_dir) / "figures" / "rom" / "wing"
    return {
        by: pd.read_csv(folder / f"compare_per_{by}.csv")
        for by in ("camber", "re")
        if (folder / f"compare_per_{by}.csv").is_file()
    }


def fmt(value: Any) -> str:
    if isinstance(value, float):
        if math.isnan(value):
            return "—"
        return f"{value:.4g}" if abs(value) < 1e5 else f"{value:.3e}"
    return str(value)


def target_table(metrics: dict[str, float], targets: dict | None = None) -> pd.DataFrame:
    """Each issue target with the measured value, the paper's figure and whether it holds."""
    rows = []
    for key, (bound, kind) in (TARGETS if targets is None else targets).items():
        value = metrics.get(key, float("nan"))
        met = bool(value <= bound) if kind == "max" else bool(value >= bound)
        rows.append(
            {
                "metric": key,
                "value": value,
                "target": f"{'<=' if kind == 'max' else '>='} {bound:g}",
                "met": met and np.isfinite(value),
                "paper": PAPER.get(key, float("nan")),
            }
        )
    return pd.DataFrame(rows)


def summary_tables(results: StudyResults) -> list[Any]:
    """Rich tables for the terminal: ROM accuracy and speed per variant, mean lap figures per experiment."""
    from rich.table import Table

    rom = Table(title="PI-ROM on the test split (source: Tables 1-3)")
    for column in ("model", "CL nMAPE %", "CD nMAPE %", "CD R2", "speedup vs XFOIL"):
        rom.add_column(column, justify="left" if column == "model" else "right")
    for iteration in ("iteration1", "iteration2"):
        cl, cd = source_accuracy(iteration, "cl"), source_accuracy(iteration, "cd")
        rom.add_row(
            f"source {iteration}",
            fmt(cl["nmape"]),
            fmt(cd["nmape"]),
            fmt(cd["r2"]),
            fmt(SOURCE_SPEED["speedup_vs_xfoil"]),
            style="dim",
        )
    for variant in results.variants:
        m = results.rom[variant]
        rom.add_row(
            variant,
            *(fmt(m.get(k, math.nan)) for k in ("test_cl_nmape", "test_cd_nmape", "test_cd_r2", "speedup_vs_xfoil")),
        )

    circuits = [t for t in results.tracks if t != "sprint"]
    laps = Table(title=f"Laps: sprint vs source Table 4; {len(circuits)} circuits: mean lap time vs fixed")
    for column in ("experiment", "sprint s", "sprint drag kJ", "source s", "source kJ", "circuits vs fixed s"):
        laps.add_column(column, justify="left" if column == "experiment" else "right")
    for experiment in results.experiments:
        sprint = results.lap.get((experiment, "sprint"), {})
        gains = [
            results.lap[(experiment, t)]["lap_time_s"] - results.lap[("fixed", t)]["lap_time_s"]
            for t in circuits
            if (experiment, t) in results.lap and ("fixed", t) in results.lap
        ]
        source = SOURCE_LAP.get(experiment, (math.nan, math.nan))
        laps.add_row(
            experiment,
            fmt(sprint.get("lap_time_s", math.nan)),
            fmt(sprint.get("energy_drag_kj", math.nan)),
            fmt(source[0]),
            fmt(source[1]),
            fmt(sum(gains) / len(gains) if gains else math.nan),
        )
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
