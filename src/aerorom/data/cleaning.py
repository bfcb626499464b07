"""Cleaning of XFOIL polars: drop unusable rows, flag points that break a polar's smoothness.

Outliers (flagged, kept in ``all.csv``, excluded from the splits): each point is compared with a quadratic fitted
through its neighbours within ``outlier_window`` positions on either side, the point itself left out. ``cl`` is
compared directly and ``cd`` through ``log(cd)`` (so drag is judged relatively). A point is an outlier when
its residual exceeds ``outlier_mad`` robust standard deviations (1.4826 x median absolute residual of the polar)
*and* an absolute floor (``outlier_min_cl``, ``outlier_min_log_cd``), so that very smooth polars, whose MAD is
tiny, do not get their ordinary curvature flagged. The worst point is flagged first and the fits are redone
without it, until no point exceeds the limit, so one jump does not drag its neighbours along.

At most ``outlier_max_flags`` points are flagged per polar and quantity. Without that cap the worst-first loop
cascades on polars that run into stall: once the first post-stall point is left out, its neighbours are judged
against fits reaching further into a curve that genuinely bends, exceed the limit in turn, and so on (53 of 57
points of NACA4.5412 at Re 1.5e5 were flagged). A genuine jump is isolated, so a few flags per quantity are
enough; the limit itself (MAD of the first pass and the absolute floor) is unchanged.

A flapped coordinate section (the ``section`` dataset, the S1223) has a band below
``coordinate_section.separated_below_deg`` (-2 deg) where its lower surface separates and XFOIL settles on
different solutions from one flap angle to the next. This filter judges one polar along alpha, so it flags the
band's points where the polar itself jumps (the re-attachment; 324 of the section's 449 outliers lie in the band)
but it cannot see a jump between flap angles, and removing the whole band here would silently narrow every split's
angle range. Its points are therefore cleaned exactly like all others and the unflagged ones kept in the splits;
:func:`aerorom.data.prepare.clean_all` counts them apart (the ``band_*`` columns of ``cleaning_report.csv``), so
whoever fits or scores on the data decides, and reports, what the band weighs.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from aerorom.data.spec import DatasetConfig
from aerorom.data.tables import POLAR_VALUES

#: Why a row can be dropped, in the order the rules are applied (columns of cleaning_report.csv).
DROP_REASONS = ["nan", "duplicate", "nonpositive_cd"]


def clean_polar(frame: pd.DataFrame) -> tuple[pd.DataFrame, dict[str, int]]:
    """Drop unusable rows of one polar (in the order of :data:`DROP_REASONS`), sorted by angle.

    ``frame`` has the processed column names. Returns the kept rows and the number dropped per reason.
    A repeated angle keeps its first row: XFOIL writes the upward branch first, started from the attached
    solution at 0 deg.
    """
    counts = {}
    bad = frame[POLAR_VALUES].isna().any(axis=1) | ~np.isfinite(frame[POLAR_VALUES].to_numpy(float)).all(axis=1)
    counts["nan"] = int(bad.sum())
    frame = frame[~bad]
    dup = frame.duplicated(subset=["alpha_deg"], keep="first")
    counts["duplicate"] = int(dup.sum())
    frame = frame[~dup]
    nonpositive = frame["cd"] <= 0
    counts["nonpositive_cd"] = int(nonpositive.sum())
    frame = frame[~nonpositive]
    return frame.sort_values("alpha_deg", kind="stable").reset_index(drop=True), counts


def loo_residuals(x: np.ndarray, y: np.ndarray, window: int, exclude: np.ndarray | None = None) -> np.ndarray:
    """Residual of each point against a quadratic through its ``window`` nearest usable neighbours per side.

    The point itself and points in ``exclude`` are left out of every fit. NaN where fewer than 4 neighbours exist
    (nothing to judge against).
    """
    usable = np.flatnonzero(~exclude) if exclude is not None else np.arange(len(x))
    out = np.full(len(x), np.nan)
    for i in range(len(x)):
        below = usable[usable < i][-window:]
        above = usable[usable > i][:window]
        nb = np.concatenate([below, above])
        if len(nb) < 4:
            continue
        coef = np.polyfit(x[nb] - x[i], y[nb], 2)
        out[i] = y[i] - coef[-1]
    return out


def flag_outliers(frame: pd.DataFrame, spec: DatasetConfig) -> np.ndarray:
    """Boolean mask of points breaking the polar's smoothness in cl or log(cd) (rule in the module docstring).

    Flags one point at a time, worst first, and refits without it, so a jump does not also condemn the
    neighbours whose fits it spoiled; stops after ``spec.outlier_max_flags`` flags per quantity.
    """
    x = frame["alpha_deg"].to_numpy(float)
    mask = np.zeros(len(x), dtype=bool)
    for y, floor in (
        (frame["cl"].to_numpy(float), spec.outlier_min_cl),
        (np.log(frame["cd"].to_numpy(float)), spec.outlier_min_log_cd),
    ):
        first = loo_residuals(x, y, spec.outlier_window)
        finite = np.isfinite(first)
        if finite.sum() < 5:
            continue
        limit = max(spec.outlier_mad * 1.4826 * np.median(np.abs(first[finite])), floor)
        flagged = np.zeros(len(x), dtype=bool)
        for _ in range(spec.outlier_max_flags):
            r = np.abs(loo_residuals(x, y, spec.outlier_window, exclude=flagged))
            r[flagged | ~np.isfinite(r)] = 0.0
            worst = int(np.argmax(r))
            if r[worst] <= limit:
                break
            flagged[worst] = True
        mask |= flagged
    return mask
