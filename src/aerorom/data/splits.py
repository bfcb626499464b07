"""Train / val / test assignment by whole polars.

* test = every polar at a Reynolds number in ``test_re`` (the source study holds out Re = 1e6);
* val, by Reynolds number (``val_re`` set): every training polar at the Re in ``val_re``. This mimics the test
  condition, extrapolating to a higher Re the model has not seen (validation on the highest training Re for a
  test at a higher one); ``val_fraction`` is then ignored (``val_re`` wins);
* val, by polar (``val_re`` empty): a seeded hold-out of whole (airfoil, Re) polars from the training Reynolds
  numbers. Whole polars, not single angles, because neighbouring angles 0.5 deg apart are nearly identical:
  validating on them would measure interpolation and reward overfitting. The chosen polars use distinct airfoils
  and distinct Re where possible, so every airfoil and every training Re keeps data in train. This measures
  interpolation between training Re and was found not to predict the error of a Re extrapolation.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from aerorom.data.spec import DatasetConfig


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
    """train / val / test label per row (see the module docstring for the rule; ``val_re`` wins over
    ``val_fraction``)."""
    test = table["re"].isin([float(r) for r in spec.test_re])
    if spec.val_re:
        is_val = table["re"].isin([float(r) for r in spec.val_re]) & ~test
    else:
        train_polars = sorted({(a, r) for a, r in zip(table.loc[~test, "airfoil"], table.loc[~test, "re"])})
        val = choose_val_polars(train_polars, spec.val_fraction, seed)
        is_val = pd.Series([(a, r) in val for a, r in zip(table["airfoil"], table["re"])], index=table.index) & ~test
    return pd.Series(np.where(test, "test", np.where(is_val, "val", "train")), index=table.index)
