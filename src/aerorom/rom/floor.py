"""How close the ROM is to what the data themselves allow: its test error beside interpolating the neighbouring polars.

The ``aerorom-floor`` app runs it on a trained model and its dataset (the pipeline's ``floor`` stage: the deployed
wing model) and writes ``metrics/floor/<model>.json``.

Every test polar of the wing split is held out along one axis (its camber or its Reynolds number; the few held out
along both are left out and counted). Each of its points is predicted from the polars beside it at the same angle of
attack, using only polars the deployed model trained on (train + val):

- ``linear``: the two neighbours (linear in camber, or in ln Re);
- ``cubic``: four neighbours, Lagrange weights in the same coordinate.

On the points where all four neighbours converged, the table gives the mean absolute CL and CD error of both
interpolants and of the ROM, per angle-of-attack band. What it tells: a smooth interpolant's error has two parts,
curvature (shrinks from linear to cubic) and the polar-to-polar scatter of XFOIL's own solutions (does not; a
cubic's weights -1/16, 9/16, 9/16, -1/16 carry sqrt(1.64) of the scatter's standard deviation where the held-out
point adds sqrt(1)). Where cubic is no better than linear the band is scatter-dominated, and the scatter of the
held-out point itself, about cubic / sqrt(1.64), is an error no smooth model of these data goes below.
The test split is only scored; nothing here is used for a choice.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from aerorom.rom.evaluation import predictions

BANDS = (-90.0, -5.0, 10.0, 13.0, 16.0, 90.0)  # deg: negative stall, attached, stall onset, stall, post-stall
STENCILS = {"linear": (-1, 1), "cubic": (-2, -1, 1, 2)}
CUBIC_SCATTER_FACTOR = math.sqrt(1.0 + 2 * (1 / 16) ** 2 + 2 * (9 / 16) ** 2)  # held-out point + weighted neighbours


def _lagrange(x: np.ndarray, x0: float) -> np.ndarray:
    """Weights of the polynomial through nodes ``x`` evaluated at ``x0``."""
    w = np.ones(len(x))
    for i in range(len(x)):
        for j in range(len(x)):
            if j != i:
                w[i] *= (x0 - x[j]) / (x[i] - x[j])
    return w


def interpolate_held_out(test: pd.DataFrame, seen: pd.DataFrame) -> tuple[pd.DataFrame, int]:
    """``test`` with ``{stencil}_cl``/``{stencil}_cd`` columns (NaN where a neighbour point is missing) and the
    number of polars held out along both axes (left out)."""
    cambers = np.sort(seen["camber"].round(6).unique())
    res = np.sort(seen["re"].unique())
    lookup = seen.assign(camber=seen["camber"].round(6)).set_index(["camber", "re", "alpha_deg"])[["cl", "cd"]]
    lookup = lookup[~lookup.index.duplicated()]
    all_cambers = np.union1d(cambers, test["camber"].round(6).unique())
    all_res = np.union1d(res, test["re"].unique())
    out, corners = [], 0
    for (camber, re), polar in test.groupby([test["camber"].round(6), "re"]):
        held_c, held_r = camber not in cambers, re not in res
        if held_c and held_r:
            corners += 1
            continue
        if not (held_c or held_r):
            continue  # a polar whose camber and Re were both trained on cannot be in an interpolation test split
        grid, coord = (all_cambers, lambda v: v) if held_c else (all_res, np.log)
        i = int(np.searchsorted(grid, camber if held_c else re))
        polar = polar.copy()
        for name, offsets in STENCILS.items():
            idx = [i + o for o in offsets]
            cl = np.full(len(polar), np.nan)
            cd = np.full(len(polar), np.nan)
            if min(idx) >= 0 and max(idx) < len(grid):
                nodes = grid[idx]
                if all((n in cambers) if held_c else (n in res) for n in nodes):
                    w = _lagrange(coord(nodes), coord(camber if held_c else re))
                    keys = [
                        [(n, re, a) if held_c else (camber, n, a) for n in nodes] for a in polar["alpha_deg"].to_numpy()
                    ]
                    values = lookup.reindex([k for row in keys for k in row]).to_numpy().reshape(len(polar), -1, 2)
                    cl, cd = values[:, :, 0] @ w, values[:, :, 1] @ w  # NaN if any neighbour point is missing
            polar[f"{name}_cl"], polar[f"{name}_cd"] = cl, cd
        out.append(polar)
    if not out:
        raise ValueError(
            f"no test polar is held out along one axis only ({corners} along both): nothing to interpolate; "
            "the floor needs a test split of held-out cambers or Reynolds numbers (like dataset=wing)"
        )
    return pd.concat(out, ignore_index=True), corners


def floor_table(table: pd.DataFrame) -> pd.DataFrame:
    """Mean absolute errors per alpha band (rows) of ``rom``, ``linear`` and ``cubic`` (columns ``*_cl``/``*_cd``)."""
    band = pd.cut(table["alpha_deg"], BANDS)
    err = pd.DataFrame({"n": 1.0}, index=table.index)
    for q in ("cl", "cd"):
        err[f"rom_{q}"] = (table[f"{q}_pred"] - table[q]).abs()
        for name in STENCILS:
            err[f"{name}_{q}"] = (table[f"{name}_{q}"] - table[q]).abs()
    rows = err.groupby(band, observed=True).agg({c: ("sum" if c == "n" else "mean") for c in err.columns})
    rows.index = [f"alpha ({iv.left:g}, {iv.right:g}]" for iv in rows.index]
    total = err.mean().to_frame("all").T
    total["n"] = float(len(err))
    return pd.concat([rows, total])


def data_floor(model: Any, test: pd.DataFrame, seen: pd.DataFrame) -> dict[str, Any]:
    """The model's and both interpolants' mean absolute CL and CD errors per alpha band on the test points whose four
    neighbours converged (``bands``), how many points and corner polars that is, and the scatter floor estimate.

    ``model`` is a loaded ROM (anything :func:`aerorom.rom.evaluation.predictions` takes); ``seen`` is what it trained
    on (train + val), the only polars the interpolants may use.
    """
    table, corners = interpolate_held_out(test, seen)
    table = predictions(model, table)
    common = table.dropna(subset=[f"{n}_{q}" for n in STENCILS for q in ("cl", "cd")])
    result = floor_table(common)
    # the bands' cubic error weighted by their points, over the points, over the scatter's share of it
    bands, n_all = result[result.index != "all"], result.loc["all", "n"]
    scatter = {q: float((bands[f"cubic_{q}"] * bands["n"]).sum() / n_all / CUBIC_SCATTER_FACTOR) for q in ("cl", "cd")}
    return {
        "points": int(len(common)),
        "points_one_axis": int(len(table)),
        "polars_held_out_both_axes": corners,
        "bands": {str(band): {k: float(v) for k, v in row.items()} for band, row in result.iterrows()},
        "scatter_floor_cl_mae": scatter["cl"],
        "scatter_floor_cd_mae": scatter["cd"],
    }


def floor_frame(result: dict[str, Any]) -> pd.DataFrame:
    """:func:`data_floor`'s ``bands`` as a table, one row per band in alpha order and ``all`` last (a JSON round trip
    sorts the bands as text), columns ``n`` and the ROM's and both interpolants' CL then CD errors."""

    def left_edge(band: str) -> float:
        return math.inf if band == "all" else float(band.split("(")[1].split(",")[0])

    frame = pd.DataFrame(result["bands"]).T
    frame = frame.loc[sorted(frame.index, key=left_edge)]
    frame.index.name = "band"
    columns = ["n", "rom_cl", "linear_cl", "cubic_cl", "rom_cd", "linear_cd", "cubic_cd"]
    return frame[[c for c in columns if c in frame.columns]]
