"""Accuracy of a section model on unseen data: predictions, metrics, breakdowns, drag positivity on a grid."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from sklearn.metrics import mean_absolute_error, r2_score

from aerorom.config import require
from aerorom.rom.metrics import coefficient_metrics, range_nmape
from aerorom.rom.pirom import PIROM


@dataclass
class EvaluateConfig:
    """Schema of the ``evaluate`` config node (speed benchmark sizes, NeuralFoil comparison)."""

    n_single: int = 20000  # timed single queries per repeat
    n_batch: int = 100000  # size of the timed batch
    repeats: int = 5  # timeit repeats (best is reported, median too)
    xfoil_repeats: int = 3  # XFOIL runs per timing (median)
    neuralfoil: bool = True  # compare with NeuralFoil if installed (the `neuralfoil` extra)

    def __post_init__(self):
        for key in ("n_single", "n_batch", "repeats", "xfoil_repeats"):
            require(getattr(self, key) >= 1, f"evaluate.{key} must be >= 1, got {getattr(self, key)}")


def predictions(rom: PIROM, df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with ``cl_pred``, ``cd_pred``, signed errors and the envelope flag."""
    a, c, r = (df[k].to_numpy(float) for k in ("alpha_deg", "camber", "re"))
    cl, cd = rom.predict(a, c, r)
    out = df.copy()
    out["cl_pred"], out["cd_pred"] = cl, cd
    out["cl_err"], out["cd_err"] = cl - out["cl"], cd - out["cd"]
    out["in_envelope"] = rom.in_envelope(a, c, r)
    return out


def evaluate(rom: PIROM, test_df: pd.DataFrame, prefix: str = "test") -> dict[str, float]:
    """MAE, range-normalised MAPE, R^2 (scikit-learn) for CL and CD, plus the out-of-envelope fraction."""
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
        row = {by: key, "n": len(g)}
        for name in ("cl", "cd"):
            row[f"{name}_mae"] = mean_absolute_error(g[name], g[f"{name}_pred"])
            row[f"{name}_nmape"] = range_nmape(g[name], g[f"{name}_pred"])
            row[f"{name}_r2"] = r2_score(g[name], g[f"{name}_pred"]) if len(g) > 1 else float("nan")
            row[f"{name}_max_abs"] = float(np.abs(g[f"{name}_err"]).max())
        rows.append(row)
    return pd.DataFrame(rows)


def drag_positivity(rom: PIROM, n_alpha: int = 81, n_camber: int = 21, n_re: int = 21) -> dict[str, float]:
    """Minimum predicted CD and count of CD <= 0 on a dense (alpha, camber, Re) grid over the envelope."""
    env = rom.envelope
    a = np.linspace(*env["alpha_deg"], n_alpha)
    c = np.linspace(*env["camber"], n_camber)
    r = np.geomspace(*env["re"], n_re)
    aa, cc, rr = np.meshgrid(a, c, r, indexing="ij")
    _, cd = rom.predict(aa, cc, rr)
    return {
        "grid_points": float(cd.size),
        "grid_cd_min": float(cd.min()),
        "grid_cd_nonpositive": float((cd <= 0).sum()),
    }
