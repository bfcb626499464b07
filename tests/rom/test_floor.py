"""aerorom.rom.floor: the neighbouring-polar interpolants the ROM is compared with, and the floor figures."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from aerorom.rom import floor

CAMBERS = np.round(np.arange(0.0, 0.0601, 0.005), 4)
RES = np.array([1.5e5, 1.9e5, 2.4e5, 3.04e5, 3.85e5, 4.87e5, 6.16e5])
ALPHAS = np.arange(-4.0, 12.01, 1.0)


def _grid(cl, cd) -> pd.DataFrame:
    c, r, a = (x.ravel() for x in np.meshgrid(CAMBERS, RES, ALPHAS, indexing="ij"))
    return pd.DataFrame({"camber": c, "re": r, "alpha_deg": a, "cl": cl(a, c, np.log(r)), "cd": cd(a, c, np.log(r))})


def _split(df: pd.DataFrame, camber: float, re: float) -> tuple[pd.DataFrame, pd.DataFrame]:
    held = np.isclose(df["camber"], camber) | (df["re"] == re)
    return df[held].reset_index(drop=True), df[~held].reset_index(drop=True)


def _cubic_grid() -> pd.DataFrame:
    return _grid(lambda a, c, x: 0.1 * a + 40 * c**3 - 2 * c + 0.01 * x**3, lambda a, c, x: 0.01 + 0.0 * a + 0.1 * c)


def test_cubic_is_exact_on_a_cubic_and_linear_on_a_line_along_either_axis():
    test, seen = _split(_cubic_grid(), 0.025, 3.04e5)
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


def test_floor_scores_the_rom_on_the_points_both_interpolants_cover(rom):
    """The bands partition those points; the ROM's errors are its own; a cubic in the data leaves no scatter."""
    test, seen = _split(_cubic_grid(), 0.025, 3.04e5)
    result = floor.data_floor(rom, test, seen)
    table = floor.floor_frame(json.loads(json.dumps(result)))  # as the report reads it back
    assert result["points_one_axis"] == len(test) - len(ALPHAS) and result["polars_held_out_both_axes"] == 1
    assert table.loc["all", "n"] == result["points"] == table.drop("all")["n"].sum()
    held = test[~(np.isclose(test["camber"], 0.025) & (test["re"] == 3.04e5))]
    cl, cd = rom.predict(*(held[k].to_numpy() for k in ("alpha_deg", "camber", "re")), outside="extrapolate")
    assert table.loc["all", "rom_cl"] == pytest.approx(np.abs(cl - held["cl"]).mean(), rel=1e-12)
    assert table.loc["all", "rom_cd"] == pytest.approx(np.abs(cd - held["cd"]).mean(), rel=1e-12)
    assert result["scatter_floor_cl_mae"] < 1e-9 < table.loc["all", "linear_cl"]


def test_bands_come_back_in_alpha_order_with_the_whole_set_last():
    bands = {
        "alpha (10, 13]": {"n": 1.0},
        "all": {"n": 6.0},
        "alpha (-5, 10]": {"n": 3.0},
        "alpha (-90, -5]": {"n": 2.0},
    }
    assert list(floor.floor_frame({"bands": bands}).index) == [
        "alpha (-90, -5]",
        "alpha (-5, 10]",
        "alpha (10, 13]",
        "all",
    ]


def test_a_test_split_without_one_axis_held_out_polars_is_refused_by_name():
    test, seen = _split(_cubic_grid(), 0.025, 3.04e5)
    corner = test[np.isclose(test["camber"], 0.025) & (test["re"] == 3.04e5)]
    with pytest.raises(ValueError, match="no test polar is held out along one axis only"):
        floor.interpolate_held_out(corner, seen)
