"""Accuracy metrics of predicted (CL, CD), used for validation during training and for test evaluation."""

from __future__ import annotations

import numpy as np


def mean_absolute_error(y_true, y_pred) -> float:
    return float(np.mean(np.abs(np.asarray(y_true, dtype=float) - np.asarray(y_pred, dtype=float))))


def r2_score(y_true, y_pred) -> float:
    """Coefficient of determination, 1 - SS_res / SS_tot (a constant truth: 1 if matched exactly, else 0).

    Plain NumPy, so neither training nor evaluation needs scikit-learn."""
    y_true, y_pred = np.asarray(y_true, dtype=float), np.asarray(y_pred, dtype=float)
    ss_res = float(np.sum((y_true - y_pred) ** 2))
    ss_tot = float(np.sum((y_true - y_true.mean()) ** 2))
    if ss_tot == 0.0:
        return 1.0 if ss_res == 0.0 else 0.0
    return 1.0 - ss_res / ss_tot


def range_nmape(y_true, y_pred) -> float:
    """Range-normalised MAPE [%]: 100 * MAE / (max - min of the true values), the source study's definition."""
    y_true = np.asarray(y_true, dtype=float)
    span = float(np.ptp(y_true)) if y_true.size else 0.0
    return float("nan") if span == 0.0 else 100.0 * mean_absolute_error(y_true, y_pred) / span


def coefficient_metrics(cl_true, cd_true, cl_pred, cd_pred, prefix: str) -> dict[str, float]:
    """``<prefix>_{cl,cd}_{mae,nmape,r2,max_abs}`` plus ``<prefix>_n`` and ``<prefix>_cd_min_pred``."""
    out: dict[str, float] = {f"{prefix}_n": float(np.size(cl_true))}
    for name, true, pred in (("cl", cl_true, cl_pred), ("cd", cd_true, cd_pred)):
        true, pred = np.asarray(true, dtype=float), np.asarray(pred, dtype=float)
        out[f"{prefix}_{name}_mae"] = float(mean_absolute_error(true, pred))
        out[f"{prefix}_{name}_nmape"] = range_nmape(true, pred)
        out[f"{prefix}_{name}_r2"] = float(r2_score(true, pred)) if true.size > 1 else float("nan")
        out[f"{prefix}_{name}_max_abs"] = float(np.max(np.abs(true - pred)))
    out[f"{prefix}_cd_min_pred"] = float(np.min(cd_pred))
    return out


def objective(metrics: dict[str, float], prefix: str = "val") -> float:
    """One scalar to minimise: the sum of the CL and CD range-normalised MAPEs (both dimensionless %)."""
    return float(metrics[f"{prefix}_cl_nmape"] + metrics[f"{prefix}_cd_nmape"])
