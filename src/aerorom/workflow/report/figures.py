"""The report's figures: accuracy against the source, and every strategy's difference from the fixed wing."""

from __future__ import annotations

import math

import numpy as np

from aerorom.workflow.report.source_study import source_accuracy
from aerorom.workflow.report.tables import StudyResults


def figure_accuracy(results: StudyResults):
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


def figure_vs_fixed(results: StudyResults, metric: str, label: str, relative: bool):
    """Each strategy's difference from the fixed wing per track: absolute laps hide 0.1 s in 100 s."""
    import matplotlib.pyplot as plt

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
