"""Figures of the data layer: a prepared dataset's polars, splits and outliers; a section at its flap angles."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from aerorom.data.xfoil import FlapGeometry


def plot_polars(table: pd.DataFrame, max_airfoils: int = 6):
    """cl(alpha) and cd(alpha) per airfoil, one line per Re, split shown by line style, outliers as red crosses.

    Built on a bare matplotlib ``Figure`` (Agg, no pyplot state); the first ``max_airfoils`` airfoils are shown.
    """
    from matplotlib.figure import Figure

    names = list(dict.fromkeys(table["airfoil"]))[:max_airfoils]
    fig = Figure(figsize=(3.2 * len(names), 6.0))
    axes = np.atleast_2d(fig.subplots(2, len(names), sharex=True, squeeze=False))
    styles = {"train": "-", "val": "--", "test": ":"}
    res = sorted(table["re"].unique())
    colours = {r: f"C{i % 10}" for i, r in enumerate(res)}
    for col, name in enumerate(names):
        sub = table[table["airfoil"] == name]
        for r, polar in sub.groupby("re"):
            split = polar["split"].iloc[0]
            for row, key in enumerate(("cl", "cd")):
                ax = axes[row, col]
                ax.plot(
                    polar["alpha_deg"],
                    polar[key],
                    styles.get(split, "-"),
                    color=colours[r],
                    lw=1.2,
                    label=f"Re {r:.3g} ({split})",
                )
                bad = polar[polar["outlier"]]
                ax.plot(bad["alpha_deg"], bad[key], "x", color="red", ms=7)
        axes[0, col].set_title(name)
        axes[1, col].set_xlabel("alpha [deg]")
        axes[1, col].set_yscale("log")
    axes[0, 0].set_ylabel("cl")
    axes[1, 0].set_ylabel("cd (log)")
    axes[0, 0].legend(fontsize=7)
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
    fig.suptitle("XFOIL polars (red x: smoothness outliers, excluded from splits)")
    return fig


def plot_flapped_section(geometries: Sequence[FlapGeometry], nodes: bool = False):
    """One section at several flap angles, overlaid at true aspect, hinge marked (a bare matplotlib ``Figure``).

    Parameters
    ----------
    geometries : sequence of FlapGeometry
        The section at its flap angles, as XFOIL builds them (:func:`aerorom.data.xfoil.flap_geometry`).
    nodes : bool
        Draw XFOIL's panel nodes (what the solver sees) instead of its buffer contour.

    Returns
    -------
    matplotlib.figure.Figure
        x/c against y/c [chords], one line per deflection [deg], labelled; save it with
        :func:`aerorom.io.save_figure`.
    """
    from matplotlib.figure import Figure

    if not geometries:
        raise ValueError("plot_flapped_section needs at least one flap geometry")
    fig = Figure(figsize=(8.0, 3.6))
    ax = fig.subplots()
    for i, geometry in enumerate(sorted(geometries, key=lambda g: g.flap_deg)):
        xy = geometry.panels if nodes else geometry.buffer
        ax.plot(
            xy[:, 0],
            xy[:, 1],
            ".-" if nodes else "-",
            color=f"C{i % 10}",
            lw=1.2,
            ms=2,
            label=f"flap {geometry.flap_deg:g} deg",
        )
    hinges = np.array([g.hinge for g in geometries])
    ax.plot(hinges[:, 0], hinges[:, 1], "k+", ms=9, label=f"hinge x/c {geometries[0].hinge_x:g}")
    ax.set_aspect("equal")
    ax.set_xlabel("x/c")
    ax.set_ylabel("y/c")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))  # outside: the contours fill the box
    ax.set_title(f"{geometries[0].airfoil}: plain flap through XFOIL's GDES FLAP (+ trailing edge down)")
    return fig
