"""The processed tables (``data/processed/<dataset>/{all,train,val,test}.csv``): their columns and the one reader.

Every layer reads processed data through :func:`read_table` (training, evaluation, the plant's XFOIL table), so
the outlier filter and the input checks exist once. Columns are SI units or fractions of chord (see
``docs/ARCHITECTURE.md``).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

#: Columns of the processed tables (the data contract).
#: The values XFOIL gives per angle (``polars.POLAR_COLUMNS`` in this schema's names).
POLAR_VALUES = ["alpha_deg", "cl", "cd", "cdp", "cm", "xtr_top", "xtr_bot"]
COLUMNS = ["airfoil", "camber", "camber_pos", "thickness", "re", "ncrit", *POLAR_VALUES, "outlier", "split"]
#: A flapped dataset's (a coordinate section at its flap angles) extra column: the deflection [deg, + trailing edge
#: down], after the section's geometry. Only those tables carry it, so the NACA datasets' tables stay as they were.
FLAP_COLUMN = "flap_deg"
FLAPPED_COLUMNS = [*COLUMNS[:4], FLAP_COLUMN, *COLUMNS[4:]]
#: What a section model is queried with, and what it answers: angle, shape, Reynolds number. The shape is the NACA
#: family's camber, or a flapped section's deflection (:func:`query_columns`).
QUERY_COLUMNS = ("alpha_deg", "camber", "re")
FLAP_QUERY_COLUMNS = ("alpha_deg", FLAP_COLUMN, "re")
COEFFICIENT_COLUMNS = ("cl", "cd")
REQUIRED_COLUMNS = (*QUERY_COLUMNS, *COEFFICIENT_COLUMNS)
SPLITS = ("all", "train", "val", "test")


def query_columns(frame: pd.DataFrame) -> tuple[str, str, str]:
    """The query columns of a table: :data:`FLAP_QUERY_COLUMNS` for a flapped section's (its camber is one
    section's, the same in every row), else :data:`QUERY_COLUMNS`."""
    return FLAP_QUERY_COLUMNS if FLAP_COLUMN in frame.columns else QUERY_COLUMNS


class TableError(ValueError):
    """A processed table is missing, lacks columns or holds non-finite values; the message names the file."""


def usable_rows(frame: pd.DataFrame) -> pd.DataFrame:
    """The rows a model may learn from or be judged on: flagged smoothness outliers removed."""
    if "outlier" in frame.columns:
        return frame[~frame["outlier"].astype(bool)]
    return frame


def check_table(frame: pd.DataFrame, what: str, required: Sequence[str] = REQUIRED_COLUMNS) -> pd.DataFrame:
    """``frame`` without outliers, after checking it has ``required`` columns, rows, and finite values there."""
    missing = [c for c in required if c not in frame.columns]
    if missing:
        raise TableError(f"{what}: missing columns {missing}")
    frame = usable_rows(frame)
    if frame.empty:
        raise TableError(f"{what}: no usable rows")
    numeric = [c for c in required if c != "airfoil"]
    values = frame[numeric].to_numpy(dtype=float)
    finite = np.isfinite(values).all(axis=1)
    if not finite.all():
        row = int(np.flatnonzero(~finite)[0])
        raise TableError(f"{what}: non-finite value in data row {row + 1} ({dict(zip(numeric, values[row]))})")
    return frame


def read_table(
    source: str | os.PathLike,
    split: str | None = None,
    *,
    drop_outliers: bool = True,
    required: Sequence[str] = (*REQUIRED_COLUMNS, "airfoil"),
) -> pd.DataFrame:
    """Read a processed table: ``read_table(dataset_dir, "train")`` or ``read_table(path_to_csv)``.

    With ``drop_outliers`` (the default) flagged outliers are removed and the ``required`` columns are checked
    for finite values; without it the file is returned as written (``all.csv`` keeps its outliers, flagged).
    """
    if split is not None and split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; choose from {list(SPLITS)}")
    path = Path(source) / f"{split}.csv" if split is not None else Path(source)
    if not path.is_file():
        raise FileNotFoundError(f"processed table not found: {path} (run aerorom-prepare for this dataset)")
    frame = pd.read_csv(path)
    if not drop_outliers:
        missing = [c for c in required if c not in frame.columns]
        if missing:
            raise TableError(f"{path}: missing columns {missing}")
        return frame
    return check_table(frame, str(path), required).reset_index(drop=True)
