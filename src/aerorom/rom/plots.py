"""Figures of a PI-ROM's accuracy and speed.

Plots use matplotlib's object API (``Figure``, rendered by Agg) so nothing depends on a display or pyplot state.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from aerorom.data.tables import FLAP_COLUMN, query_columns
from aerorom.rom.metrics import mean_absolute_error, r2_score
from aerorom.rom.query import EnvelopePolicy, input_names

SHAPE_LABELS = {"camber": "camber [chord fraction]", FLAP_COLUMN: "flap [deg, + trailing edge down]"}


def _section_key(table: pd.DataFrame) -> str:
    """What tells a table's sections apart: the airfoil of a NACA family, the flap angle of one flapped section."""
    return FLAP_COLUMN if FLAP_COLUMN in table.columns else "airfoil"


def _grid(n: int, width: float = 4.2, height: float = 3.4) -> tuple[Figure, list]:
    cols = min(n, 4)
    rows = int(np.ceil(n / cols))
    fig = Figure(figsize=(width * cols, height * rows), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False).ravel().tolist()
    for ax in axes[n:]:
        ax.set_visible(False)
    return fig, axes[:n]


def plot_parity(table: pd.DataFrame, title: str = "") -> Figure:
    fig, (ax_cl, ax_cd) = _grid(2, 4.6, 4.2)
    for ax, name in ((ax_cl, "cl"), (ax_cd, "cd")):
        key = _section_key(table)
        for section, g in table.groupby(key):
            ax.scatter(g[name], g[f"{name}_pred"], s=10, label=f"flap {section:g}" if key == FLAP_COLUMN else section)
        lo, hi = table[[name, f"{name}_pred"]].min().min(), table[[name, f"{name}_pred"]].max().max()
        ax.plot([lo, hi], [lo, hi], "k--", lw=1, label="ideal")
        ax.set_xlabel(f"XFOIL {name.upper()}")
        ax.set_ylabel(f"predicted {name.upper()}")
        mae, r2 = mean_absolute_error(table[name], table[f"{name}_pred"]), r2_score(table[name], table[f"{name}_pred"])
        ax.set_title(f"{name.upper()}: MAE {mae:.4g}, R² {r2:.4f}")
        ax.grid(alpha=0.3)
    ax_cl.legend(fontsize=8)
    fig.suptitle(title)
    return fig


def plot_polars(table: pd.DataFrame, title: str = "") -> Figure:
    """Per airfoil (or flap angle): CL vs alpha (top) and CD vs CL (bottom), predicted lines against XFOIL points."""
    key = _section_key(table)
    groups = list(table.groupby(key))
    fig = Figure(figsize=(4.2 * len(groups), 7.0), layout="constrained")
    axes = fig.subplots(2, len(groups), squeeze=False)
    for j, (airfoil, g) in enumerate(groups):
        for re, h in g.groupby("re"):
            h = h.sort_values("alpha_deg")
            line = axes[0, j].plot(h["alpha_deg"], h["cl_pred"], "-", lw=1.5, label=f"ROM Re {re:.2g}")[0]
            axes[0, j].plot(h["alpha_deg"], h["cl"], "o", ms=3, color=line.get_color(), label=f"XFOIL Re {re:.2g}")
            axes[1, j].plot(h["cl_pred"], h["cd_pred"], "-", lw=1.5, color=line.get_color())
            axes[1, j].plot(h["cl"], h["cd"], "o", ms=3, color=line.get_color())
        axes[0, j].set_title(f"flap {airfoil:g} deg" if key == FLAP_COLUMN else airfoil)
        axes[0, j].set_xlabel("alpha [deg]")
        axes[0, j].set_ylabel("CL")
        axes[1, j].set_xlabel("CL")
        axes[1, j].set_ylabel("CD")
        for ax in axes[:, j]:
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(title or "lines: ROM, points: XFOIL")
    return fig


def plot_error_heatmaps(table: pd.DataFrame, title: str = "") -> Figure:
    """|error| over (alpha, shape) for CL and CD (mean over Re)."""
    fig, axes = _grid(2, 5.0, 4.0)
    shape = query_columns(table)[1]
    for ax, name in zip(axes, ("cl", "cd")):
        grid = table.assign(abs_err=table[f"{name}_err"].abs()).pivot_table(
            index=shape, columns="alpha_deg", values="abs_err", aggfunc="mean"
        )
        im = ax.imshow(
            grid.to_numpy(),
            aspect="auto",
            origin="lower",
            cmap="viridis",
            extent=(grid.columns.min(), grid.columns.max(), -0.5, len(grid.index) - 0.5),
        )
        ax.set_yticks(range(len(grid.index)), [f"{c:.3g}" for c in grid.index])
        ax.set_xlabel("alpha [deg]")
        ax.set_ylabel(SHAPE_LABELS[shape])
        ax.set_title(f"|{name.upper()} error|")
        fig.colorbar(im, ax=ax)
    fig.suptitle(title)
    return fig


def plot_lift_surface(rom: EnvelopePolicy, re: float, alpha_range=None, camber_range=None, n: int = 60) -> Figure:
    """Predicted CL over an (alpha, shape) grid at one Reynolds number (contours), envelope outlined."""
    env, shape = rom.envelope, input_names(rom.envelope)[1]
    (a_lo, a_hi), (c_lo, c_hi) = alpha_range or env["alpha_deg"], camber_range or env[shape]
    a, c = np.linspace(a_lo, a_hi, n), np.linspace(c_lo, c_hi, n)
    aa, cc = np.meshgrid(a, c)
    cl, cd = rom.predict(aa, cc, np.full_like(aa, re), outside="extrapolate")  # beyond the outline on purpose
    fig, axes = _grid(2, 5.0, 4.0)
    for ax, values, label in ((axes[0], cl, "CL"), (axes[1], cl / cd, "CL/CD")):
        cs = ax.contourf(aa, cc, values, levels=20, cmap="viridis")
        ax.contour(aa, cc, values, levels=10, colors="k", linewidths=0.4)
        fig.colorbar(cs, ax=ax)
        ax.set_xlabel("alpha [deg]")
        ax.set_ylabel(SHAPE_LABELS[shape])
        ax.set_title(f"predicted {label} at Re {re:.3g}")
    return fig


def plot_speed(speed: dict[str, float], case: str = "NACA2412, Re 1e+06, α 5°") -> Figure:
    """Bar chart (log scale) of time per prediction."""
    bars = [
        ("XFOIL cold", speed.get("xfoil_query_ms", np.nan) * 1e3),
        ("XFOIL in sweep", speed.get("xfoil_sweep_point_ms", np.nan) * 1e3),
        ("ROM single", speed.get("rom_query_us", np.nan)),
        ("ROM batched", speed.get("rom_batch_us_per_query", np.nan)),
    ]
    if "neuralfoil_query_us" in speed:
        bars += [
            ("NeuralFoil single", speed["neuralfoil_query_us"]),
            ("NeuralFoil batched", speed["neuralfoil_batch_us_per_query"]),
        ]
    fig = Figure(figsize=(8, 4), layout="constrained")
    ax = fig.subplots()
    labels, values = zip(*bars)
    colours = ["tab:red", "tab:orange", "tab:blue", "tab:cyan", "tab:green", "tab:olive"]
    rects = ax.bar(labels, values, color=colours[: len(bars)])
    ax.bar_label(rects, labels=[f"{v:.3g} µs" for v in values], fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("time per prediction [µs]")
    ax.set_title(f"{case}: ROM {speed.get('speedup_vs_xfoil', np.nan):.3g}× faster than cold XFOIL")
    ax.tick_params(axis="x", labelsize=8)
    return fig


def plot_training_history(history: pd.DataFrame, title: str = "") -> Figure:
    fig = Figure(figsize=(6, 4), layout="constrained")
    ax = fig.subplots()
    if len(history):
        ax.semilogy(history["epoch"], history["train_loss"], label="train")
        if history["val_loss"].notna().any():
            ax.semilogy(history["epoch"], history["val_loss"], label="val")
            best = history.loc[history["val_loss"].idxmin()]
            ax.axvline(best["epoch"], color="k", ls=":", label=f"best epoch {int(best['epoch'])}")
        ax.legend()
    ax.set_xlabel("epoch")
    ax.set_ylabel("weighted MSE of standardised residuals")
    ax.set_title(title or "training history")
    ax.grid(alpha=0.3)
    return fig
