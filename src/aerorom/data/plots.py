"""Figures of a prepared dataset: every polar, split and outlier at a glance."""

from __future__ import annotations

import numpy as np
import pandas as pd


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
