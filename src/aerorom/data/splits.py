"""Train / val / test assignment by whole polars.

* test = every polar at a Reynolds number in ``test_re`` (the source study holds out Re = 1e6) OR with a camber in
  ``test_camber`` (the wing dataset also holds out whole sections) OR with a flap angle in ``test_flap`` (a flapped
  coordinate section, the ``section`` dataset, holds out whole flap angles);
* val, by Reynolds number, camber and/or flap angle (``val_re``, ``val_camber`` or ``val_flap`` set): every polar
  that is not test and whose Re is in ``val_re`` OR whose camber is in ``val_camber`` OR whose flap angle is in
  ``val_flap``. For the paper this mimics the test condition,
  extrapolating to a higher Re the model has not seen (validation on the highest training Re for a test at a
  higher one); ``val_fraction`` is then ignored;
* train = the rest, so train never holds a test or val camber or flap angle, nor a test or val Re;
* val, by polar (``val_re`` and ``val_camber`` empty): a seeded hold-out of whole (airfoil, Re) polars from the
  training Reynolds numbers. Whole polars, not single angles, because neighbouring angles 0.5 deg apart are
  nearly identical: validating on them would measure interpolation and reward overfitting. The chosen polars use
  distinct airfoils and distinct Re where possible, so every airfoil and every training Re keeps data in train.
  This measures interpolation between training Re and was found not to predict the error of a Re extrapolation.
  A flapped section's polars are told apart by their flap angle in the airfoil's place.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from aerorom.data.spec import DatasetConfig
from aerorom.data.tables import FLAP_COLUMN


def choose_val_polars(polars: list[tuple[str, float]], fraction: float, seed: int) -> set[tuple[str, float]]:
    """Seeded choice of ``round(fraction * n)`` whole polars (at least 1 if fraction > 0 and n > 1).

    Greedy over a seeded shuffle: a polar is taken only if its airfoil and its Re are not yet in val, so the
    hold-out spreads over airfoils and Re; the constraint is relaxed only when it cannot be met.
    """
    n_val = min(len(polars) - 1, max(1, round(fraction * len(polars)))) if fraction > 0 and len(polars) > 1 else 0
    order = [polars[i] for i in np.random.default_rng(seed).permutation(len(polars))]
    chosen: list[tuple[str, float]] = []
    for strict in (True, False):
        for polar in order:
            if len(chosen) == n_val:
                break
            if polar in chosen:
                continue
            if strict and any(polar[0] == c[0] or polar[1] == c[1] for c in chosen):
                continue
            chosen.append(polar)
    return set(chosen)


def assign_splits(table: pd.DataFrame, spec: DatasetConfig, seed: int) -> pd.Series:
    """train / val / test label per row (see the module docstring for the rule; ``val_re``/``val_camber``/
    ``val_flap`` win over ``val_fraction``)."""
    test = _held_out(table, spec.test_re, spec.test_camber, spec.test_flap)
    if spec.val_re or spec.val_camber or spec.val_flap:
        is_val = _held_out(table, spec.val_re, spec.val_camber, spec.val_flap) & ~test
    else:
        # a polar is (airfoil, Re); a flapped section's polars are (flap angle, Re), the angle in the airfoil's place
        name = table[FLAP_COLUMN].map(lambda d: f"flap {d:g}") if FLAP_COLUMN in table.columns else table["airfoil"]
        train_polars = sorted({(a, r) for a, r in zip(name[~test], table.loc[~test, "re"])})
        val = choose_val_polars(train_polars, spec.val_fraction, seed)
        is_val = pd.Series([(a, r) in val for a, r in zip(name, table["re"])], index=table.index) & ~test
    return pd.Series(np.where(test, "test", np.where(is_val, "val", "train")), index=table.index)


def _held_out(
    table: pd.DataFrame, res: list[float], cambers: list[float], flaps: list[float] | None = None
) -> pd.Series:
    """Rows whose Re is in ``res`` OR whose camber is in ``cambers`` OR whose flap angle is in ``flaps`` (membership
    up to float rounding)."""
    held = _in(table["re"], res)
    if cambers:
        held |= _in(table["camber"], cambers)
    if flaps:
        held |= _in(table[FLAP_COLUMN], flaps)
    return held


def _in(values: pd.Series, wanted: list[float]) -> pd.Series:
    if not wanted:
        return pd.Series(False, index=values.index)
    v = values.to_numpy(float)[:, None]
    w = np.asarray(wanted, dtype=float)[None, :]
    return pd.Series(np.isclose(v, w, rtol=1e-9, atol=1e-12).any(axis=1), index=values.index)
