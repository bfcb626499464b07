"""Accuracy of a section model on unseen data: predictions, metrics, breakdowns, drag positivity on a grid."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from aerorom.config import require
from aerorom.data.tables import query_columns
from aerorom.rom.ensemble import PIROMEnsemble
from aerorom.rom.metrics import coefficient_metrics
from aerorom.rom.pirom import PIROM
from aerorom.rom.query import input_names


@dataclass
class EvaluateConfig:
    """Schema of the ``evaluate`` config node (speed benchmark sizes, NeuralFoil comparison)."""

    n_single: int = 2000  # timed single queries per repeat
    n_batch: int = 100000  # size of the timed batch
    repeats: int = 5  # timeit repeats (best is reported, median too)
    xfoil_repeats: int = 3  # cold XFOIL processes timed (median)
    neuralfoil: bool = True  # compare with NeuralFoil if installed (the `neuralfoil` extra)

    def __post_init__(self):
        for key in ("n_single", "n_batch", "repeats", "xfoil_repeats"):
            require(getattr(self, key) >= 1, f"evaluate.{key} must be >= 1, got {getattr(self, key)}")


def table_queries(rom: PIROM | PIROMEnsemble, df: pd.DataFrame) -> list[np.ndarray]:
    """The model's query columns of ``df``; a ValueError if the table's shape is not the model's (a flapped
    section's model on a NACA table, or the reverse: positionally, a camber would be read as a flap angle)."""
    columns = query_columns(df)
    if columns != rom.inputs:
        raise ValueError(
            f"the table's queries are {list(columns)}, the model's inputs {list(rom.inputs)}: score a model on its "
            f"own kind of dataset (a flapped section's model on dataset=section)"
        )
    return [df[k].to_numpy(float) for k in columns]


def with_predictions(df: pd.DataFrame, cl, cd) -> pd.DataFrame:
    """``df`` with predicted ``cl_pred``, ``cd_pred`` and the signed errors ``cl_err``, ``cd_err`` (prediction -
    XFOIL): the one form of a prediction table (PI-ROM, physics baseline, NeuralFoil)."""
    out = df.copy()
    out["cl_pred"], out["cd_pred"] = cl, cd
    out["cl_err"], out["cd_err"] = out["cl_pred"] - out["cl"], out["cd_pred"] - out["cd"]
    return out


def predictions(rom: PIROM | PIROMEnsemble, df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with ``cl_pred``, ``cd_pred``, signed errors and the envelope flag."""
    a, c, r = table_queries(rom, df)
    out = with_predictions(df, *rom.predict(a, c, r, outside="extrapolate"))  # a test split may extrapolate
    out["in_envelope"] = rom.in_envelope(a, c, r)  # on purpose: flagged here
    return out


def physics_predictions(rom: PIROM | PIROMEnsemble, df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with the physics baseline's ``cl_pred``, ``cd_pred`` and errors alone (the members' mean, if each
    has its own): what the residual network adds is the difference to :func:`predictions`."""
    columns = table_queries(rom, df)
    return with_predictions(df, *np.mean([baseline.predict(*columns) for baseline in rom.baselines], axis=0))


#: The angle bands a flapped section's accuracy is also reported in [deg]: ``attached`` (-5..10, the issue's
#: attached range), ``above_band`` (from the separated band's upper bound up: the issue's targets) and ``band``
#: (below it: the lower surface separates and XFOIL jumps between solutions from one flap angle to the next).
ATTACHED_BAND_DEG = (-5.0, 10.0)


def band_masks(table: pd.DataFrame, separated_below_deg: float) -> dict[str, pd.Series]:
    alpha = table["alpha_deg"]
    lo, hi = ATTACHED_BAND_DEG
    return {
        "attached": (alpha >= lo) & (alpha <= hi),
        "above_band": alpha >= separated_below_deg,
        "band": alpha < separated_below_deg,
    }


def band_metrics(table: pd.DataFrame, prefix: str, separated_below_deg: float) -> dict[str, float]:
    """:func:`table_metrics` of each band of :func:`band_masks` (keys ``<prefix>_<band>_cl_mae``, ...)."""
    out: dict[str, float] = {}
    for band, mask in band_masks(table, separated_below_deg).items():
        if mask.any():
            out.update(table_metrics(table[mask], f"{prefix}_{band}"))
    return out


def band_table(tables: dict[str, pd.DataFrame], separated_below_deg: float) -> pd.DataFrame:
    """One row per (model, band: all points and each of :func:`band_masks`): n, CL and CD MAE and R^2."""
    rows = []
    for model, table in tables.items():
        for band, mask in {"all": table["alpha_deg"].notna(), **band_masks(table, separated_below_deg)}.items():
            part = table[mask]
            m = coefficient_metrics(part["cl"], part["cd"], part["cl_pred"], part["cd_pred"], "")
            rows.append({"model": model, "band": band, "n": len(part), **{k: m[f"_{k}"] for k in BAND_COLUMNS}})
    return pd.DataFrame(rows)


BAND_COLUMNS = ("cl_mae", "cd_mae", "cl_r2", "cd_r2")


def evaluate(rom: PIROM | PIROMEnsemble, test_df: pd.DataFrame, prefix: str = "test") -> dict[str, float]:
    """MAE, range-normalised MAPE, R^2 for CL and CD, plus the out-of-envelope fraction."""
    table = predictions(rom, test_df)
    metrics = table_metrics(table, prefix)
    metrics[f"{prefix}_out_of_envelope_frac"] = float(1.0 - table["in_envelope"].mean())
    return metrics


def table_metrics(table: pd.DataFrame, prefix: str) -> dict[str, float]:
    """Metrics of a table with ``cl, cd, cl_pred, cd_pred`` columns (ROM or NeuralFoil predictions)."""
    return coefficient_metrics(table["cl"], table["cd"], table["cl_pred"], table["cd_pred"], prefix)


def breakdown(table: pd.DataFrame, by: str) -> pd.DataFrame:
    """Per-group accuracy of a ``predictions`` table (e.g. ``by="airfoil"`` or ``by="re"``)."""
    rows = []
    for key, g in table.groupby(by, sort=True):
        m = coefficient_metrics(g["cl"], g["cd"], g["cl_pred"], g["cd_pred"], "")  # keys "_cl_mae", ...
        rows.append({by: key, "n": len(g), **{k[1:]: v for k, v in m.items() if k not in ("_n", "_cd_min_pred")}})
    return pd.DataFrame(rows)


def _grid(rom, n_alpha: int, n_camber: int, n_re: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Dense (alpha, shape, Re) grid over the envelope (Re log-spaced), as broadcast 3-D arrays."""
    (a0, a1), (c0, c1), (r0, r1) = (tuple(map(float, rom.envelope[k])) for k in input_names(rom.envelope))
    aa, cc, rr = np.meshgrid(
        np.linspace(a0, a1, n_alpha), np.linspace(c0, c1, n_camber), np.geomspace(r0, r1, n_re), indexing="ij"
    )
    return aa, cc, rr


def drag_positivity(rom, n_alpha: int = 81, n_camber: int = 21, n_re: int = 21) -> dict[str, float]:
    """Minimum predicted CD and count of CD <= 0 on a dense (alpha, camber, Re) grid over the envelope."""
    _, cd = rom.predict(*_grid(rom, n_alpha, n_camber, n_re))
    return {
        "grid_points": float(cd.size),
        "grid_cd_min": float(cd.min()),
        "grid_cd_nonpositive": float((cd <= 0).sum()),
    }


# Continuity check. The default grid halves the data's steps (alpha 0.25 deg, camber 0.25 %, Re ratio 1.125 on the
# wing envelope; a flap step of 1.46 deg on the section's -10..25 deg, where the data are 2.5-5 deg apart, so the
# camber's bound stands for the shape axis either way). Bounds per grid step, from the XFOIL data (outliers
# removed): CL changes by up to 0.13 per 0.5 deg
# of alpha (stall drops), and by up to 0.55 per 0.5 % camber or per Re step where stall moves (0.11 / 0.10 at the
# 99th percentile); a smooth model stays under half a data step's worst change. A discontinuity shows as a jump that
# does not shrink when the step is halved: ``grid_cl_refine_ratio`` (largest jump with one axis' step halved / on the
# base grid, worst axis) is ~0.5 for a Lipschitz-continuous CL and ~1 for a step.
CONTINUITY_BOUNDS = {"alpha_deg": 0.1, "camber": 0.3, "re": 0.3}
CONTINUITY_GRID = {"alpha_deg": 113, "camber": 25, "re": 23}  # the check's base grid (points per axis)
REFINE_RATIO_BOUND = 0.75
_CHUNK = 40000


def _grid_cl(rom, sizes: tuple[int, int, int], part: tuple[slice, ...] = ()) -> np.ndarray:
    """CL on the envelope grid of ``sizes``, or on its ``part`` (an index of the 3-D grid), predicted in chunks of
    ``_CHUNK``."""
    aa, cc, rr = (x[part] for x in _grid(rom, *sizes))
    flat = [x.ravel() for x in (aa, cc, rr)]
    parts = [rom.predict(*(x[i : i + _CHUNK] for x in flat))[0] for i in range(0, flat[0].size, _CHUNK)]
    return np.concatenate(parts).reshape(aa.shape)


def _max_jump(cl: np.ndarray, axis: int) -> float:
    """Largest |CL change| between neighbours along ``axis`` of a grid's CL."""
    return float(np.abs(np.diff(cl, axis=axis)).max())


def lift_continuity(
    rom,
    n_alpha: int = CONTINUITY_GRID["alpha_deg"],
    n_camber: int = CONTINUITY_GRID["camber"],
    n_re: int = CONTINUITY_GRID["re"],
) -> dict[str, float]:
    """Largest |CL change| between neighbouring points of a dense grid over the envelope, per axis, and the same
    with that axis' step halved (``grid_cl_refine_ratio``: the worst per-axis ratio of the two).

    ``grid_cl_continuous`` is 1.0 when every axis stays under :data:`CONTINUITY_BOUNDS` and the jumps shrink with
    the step (ratio <= :data:`REFINE_RATIO_BOUND`).
    """
    sizes = (n_alpha, n_camber, n_re)
    base_cl = _grid_cl(rom, sizes)  # the base grid once: each axis reads its jumps from it
    out: dict[str, float] = {}
    ok, ratio = True, 0.0
    for axis, (name, bound) in enumerate(zip(input_names(rom.envelope), CONTINUITY_BOUNDS.values())):
        base = _max_jump(base_cl, axis)
        finer = tuple(2 * n - 1 if k == axis else n for k, n in enumerate(sizes))
        # the finer grid's every other point along the axis is the base grid's: only the midpoints are predicted
        even, odd = ([slice(start, None, 2) if k == axis else slice(None) for k in range(3)] for start in (0, 1))
        fine_cl = np.empty(finer)
        fine_cl[tuple(even)] = base_cl
        fine_cl[tuple(odd)] = _grid_cl(rom, finer, tuple(odd))  # type: ignore[arg-type]
        fine = _max_jump(fine_cl, axis)
        ratio = max(ratio, fine / base if base > 0 else 0.0)
        out[f"grid_cl_jump_{name}"] = base
        ok = ok and base <= bound
    out["grid_cl_refine_ratio"] = ratio
    out["grid_cl_continuous"] = float(ok and ratio <= REFINE_RATIO_BOUND)
    return out


def compare_table(tables: dict[str, pd.DataFrame], by: str) -> pd.DataFrame:
    """Per-group CL/CD MAE and max |error| of several prediction tables side by side (columns ``<model>_<metric>``)."""
    merged: pd.DataFrame | None = None
    for label, table in tables.items():
        part = breakdown(table, by)[[by, "n", "cl_mae", "cd_mae", "cl_max_abs", "cd_max_abs", "cl_r2", "cd_r2"]]
        part = part.rename(columns={c: f"{label}_{c}" for c in part.columns if c not in (by, "n")})
        merged = part if merged is None else merged.merge(part.drop(columns="n"), on=by)
    assert merged is not None
    return merged
