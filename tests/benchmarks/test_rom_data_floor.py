"""benchmarks/rom_data_floor.py: the neighbouring-polar interpolants it compares the ROM with."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("rom_data_floor", ROOT / "benchmarks" / "rom_data_floor.py")
assert spec is not None and spec.loader is not None
floor = importlib.util.module_from_spec(spec)
spec.loader.exec_module(floor)

CAMBERS = np.round(np.arange(0.0, 0.0601, 0.005), 4)
RES = np.array([1.5e5, 1.9e5, 2.4e5, 3.04e5, 3.85e5, 4.87e5, 6.16e5])
ALPHAS = np.arange(-4.0, 12.01, 1.0)


def _grid(cl, cd) -> pd.DataFrame:
    c, r, a = (x.ravel() for x in np.meshgrid(CAMBERS, RES, ALPHAS, indexing="ij"))
    return pd.DataFrame({"camber": c, "re": r, "alpha_deg": a, "cl": cl(a, c, np.log(r)), "cd": cd(a, c, np.log(r))})


def _split(df: pd.DataFrame, camber: float, re: float) -> tuple[pd.DataFrame, pd.DataFrame]:
    held = np.isclose(df["camber"], camber) | (df["re"] == re)
    return df[held].reset_index(drop=True), df[~held].reset_index(drop=True)


def test_cubic_is_exact_on_a_cubic_and_linear_on_a_line_along_either_axis():
    df = _grid(lambda a, c, x: 0.1 * a + 40 * c**3 - 2 * c + 0.01 * x**3, lambda a, c, x: 0.01 + 0.0 * a + 0.1 * c)
    test, seen = _split(df, 0.025, 3.04e5)
    table, corners = floor.interpolate_held_out(test, seen)
    assert corners == 1  # camber 2.5 % at Re 3.04e5: held out along both axes, left out
    full = table.dropna(subset=["cubic_cl"])
    assert len(full) == len(table) and len(table) == len(test) - len(ALPHAS)
    # the log-Re grid is not exactly uniform (3 significant digits): Lagrange weights in ln Re, not 9/16
    np.testing.assert_allclose(full["cubic_cl"], full["cl"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(full["linear_cd"], full["cd"], rtol=0, atol=1e-12)  # cd is linear in camber
    assert (full["linear_cl"] - full["cl"]).abs().max() > 1e-4  # the cubic terms are not linear


def test_a_missing_neighbour_point_leaves_that_point_out_not_the_polar():
    df = _grid(lambda a, c, x: 0.1 * a + c, lambda a, c, x: 0.01 + 0 * a)
    test, seen = _split(df, 0.025, 9.99e9)  # only the camber is held out
    gone = np.isclose(seen["camber"], 0.015) & (seen["re"] == 2.4e5) & (seen["alpha_deg"] == 3.0)
    table, _ = floor.interpolate_held_out(test, seen[~gone])
    missing = table[table["cubic_cl"].isna()]
    assert len(missing) == 1 and missing.iloc[0]["alpha_deg"] == 3.0 and missing.iloc[0]["re"] == 2.4e5
    assert table["linear_cl"].notna().all()  # the linear stencil (2 % and 3 %) does not use 1.5 %
    assert table.dropna()["cubic_cl"].sub(table.dropna()["cl"]).abs().max() == pytest.approx(0, abs=1e-12)
