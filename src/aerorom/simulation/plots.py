"""Figures people look at: speed, wing settings and forces over distance; lap time and energy bars per controller."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from aerorom.io import save_figure

# the lap figures have fixed margins instead of save_figure's bbox_inches="tight", which draws every figure twice
# (a lap stage draws three per lap; see docs/performance.md)
LAP_MARGINS = dict(left=0.07, right=0.98, bottom=0.11, top=0.92)
# the wing's shape setting per trace column (LapResult.shape): panel label and scale to its unit
SHAPE_PANELS = {"camber": ("camber [% chord]", 100.0), "flap_deg": ("flap [deg]", 1.0)}
# a trace with this column is a two-wing lap (a flapped front wing besides the rear one: vehicle=f1_2026); its
# zone, flaps and aero balance get a figure of their own (plot_active_aero)
FRONT_FLAP_COLUMN = "front_flap_deg"


def _label(result) -> str:
    return f"{result.controller}"


def plot_lap(active, baseline, out_dir: str | Path) -> list[Path]:
    """speed.png (active vs fixed), wing.png (alpha, and camber or flap), forces.png (downforce, drag) over
    distance; and active_aero.png (:func:`plot_active_aero`) when the active lap is a two-wing car's."""
    out_dir = Path(out_dir)
    runs = [r for r in (baseline, active) if r is not None]
    paths = []

    fig, ax = plt.subplots(figsize=(10, 4))
    for r in runs:
        ax.plot(r.trace["s"], r.trace["v"] * 3.6, label=f"{_label(r)} ({r.metrics['lap_time_s']:.2f} s)")
    ax.set(
        xlabel="distance s [m]", ylabel="speed [km/h]", title=f"Speed over distance: {active.track} ({active.method})"
    )
    ax.grid(alpha=0.3)
    ax.legend()
    fig.subplots_adjust(**LAP_MARGINS)
    paths.append(save_figure(out_dir / "speed.png", fig, bbox_inches=None))
    plt.close(fig)

    paths.append(
        _plot_over_distance(
            runs,
            out_dir / "wing.png",
            f"Wing settings over distance: {active.track}",
            [
                ("alpha [deg]", [("alpha_deg", 1.0, "-", "")]),
                (SHAPE_PANELS[active.shape][0], [(active.shape, SHAPE_PANELS[active.shape][1], "-", "")]),
            ],
        )
    )
    paths.append(
        _plot_over_distance(
            runs,
            out_dir / "forces.png",
            f"Aerodynamic forces over distance: {active.track}",
            [
                ("downforce [kN]", [("downforce_n", 1e-3, "-", "")]),
                ("drag [kN]", [("drag_n", 1e-3, "-", " car"), ("wing_drag_n", 1e-3, "--", " wing")]),
            ],
            legend_size=8,
        )
    )
    if FRONT_FLAP_COLUMN in active.trace:
        paths.append(plot_active_aero(active, out_dir))
    return paths


def plot_active_aero(result, out_dir: str | Path) -> Path:
    """active_aero.png of a two-wing lap: speed, the front and rear flap angles and the aero balance (the front's
    share of the car's downforce, beside its share with both wings at Corner Mode) over distance, the two_mode
    controller's straight-mode zones shaded on every panel."""
    return _plot_over_distance(
        [result],
        Path(out_dir) / "active_aero.png",
        f"Active aero over distance: {result.track} ({result.controller})",
        [
            ("speed [km/h]", [("v", 3.6, "-", "")]),
            ("flap [deg]", [(FRONT_FLAP_COLUMN, 1.0, "-", " front"), ("flap_deg", 1.0, "--", " rear")]),
            (
                "front downforce [%]",
                [("balance_front_pct", 1.0, "-", ""), ("balance_ref_pct", 1.0, "--", " (Corner Mode reference)")],
            ),
        ],
        legend_size=8,
        figsize=(10, 7),
        spans=zone_spans(result.trace),
    )


def zone_spans(trace: pd.DataFrame) -> list[tuple[float, float]]:
    """(start, end) distances [m] of each run of nodes inside a straight-mode zone (``zone`` 1.0); none without
    the column (a lap whose controller has no zones)."""
    if "zone" not in trace:
        return []
    inside = (trace["zone"].to_numpy() > 0.5).astype(int)
    s = trace["s"].to_numpy()
    edges = np.diff(np.concatenate([[0], inside, [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [(float(s[a]), float(s[b])) for a, b in zip(starts, ends)]


def _plot_over_distance(
    runs,
    path: Path,
    title: str,
    panels,
    legend_size=None,
    figsize: tuple[float, float] = (10, 5),
    spans: Sequence[tuple[float, float]] = (),
) -> Path:
    """Stacked panels sharing the distance axis, the distance ranges in ``spans`` shaded on each.

    Each panel is (ylabel, [(trace column, scale, line style, label suffix)]).
    """
    fig, axes = plt.subplots(len(panels), 1, figsize=figsize, sharex=True)
    for ax, (ylabel, curves) in zip(axes, panels):
        for i, (start, end) in enumerate(spans):  # under the curves; named once, in the top panel's legend
            label = "straight-mode zone" if i == 0 and ax is axes[0] else None
            ax.axvspan(start, end, color="0.88", lw=0, zorder=0, label=label)
        for r in runs:
            for column, scale, style, suffix in curves:
                ax.plot(r.trace["s"], r.trace[column] * scale, style, label=f"{_label(r)}{suffix}")
        ax.set(ylabel=ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=legend_size)
    axes[0].set(title=title)
    axes[-1].set(xlabel="distance s [m]")
    fig.subplots_adjust(**LAP_MARGINS)
    path = save_figure(path, fig, bbox_inches=None)
    plt.close(fig)
    return path


def plot_comparison(table: pd.DataFrame, out_dir: str | Path, suffix: str = "") -> list[Path]:
    """Lap time and drag energy per controller, one group of bars per track (ROM-decided rows)."""
    out_dir = Path(out_dir)
    rows = table[table["aero"].isin(["rom", "none"])] if "aero" in table else table
    paths = []
    for metric, unit, name in (
        ("lap_time_s", "s", f"lap_time_bars{suffix}.png"),
        ("energy_drag_kj", "kJ", f"energy_bars{suffix}.png"),
    ):
        pivot = rows.pivot_table(index="track", columns="controller", values=metric, aggfunc="mean")
        fig, ax = plt.subplots(figsize=(max(6, 1.6 * len(pivot)), 4))
        rel = pivot.sub(pivot["fixed"], axis=0) if "fixed" in pivot else pivot
        rel.plot.bar(ax=ax)
        ax.set(ylabel=f"{metric} minus fixed wing [{unit}]", title=f"{metric} per controller (relative to fixed wing)")
        ax.axhline(0, color="k", lw=0.8)
        ax.grid(alpha=0.3, axis="y")
        paths.append(save_figure(out_dir / name, fig))
        plt.close(fig)
    return paths
