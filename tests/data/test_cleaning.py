"""Cleaning rules, outlier flags, splits and NACA codes, on constructed inputs.

Bad NACA codes and dataset specs: tests/data/test_robustness.py."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from aerorom.data.cleaning import clean_polar, flag_outliers
from aerorom.data.naca import naca4_code, naca4_params
from aerorom.data.spec import DatasetConfig, FamilyConfig, alphas, sample_family
from aerorom.data.splits import assign_splits, choose_val_polars

SPEC = DatasetConfig(name="t", airfoils=["NACA2412"], re=[3e5, 1e6], test_re=[1e6])


def polar_frame(alpha, cl=None, cd=None) -> pd.DataFrame:
    """A smooth attached-flow polar: linear lift, parabolic drag."""
    alpha = np.asarray(alpha, dtype=float)
    cl = 0.11 * (alpha + 2.0) if cl is None else np.asarray(cl, dtype=float)
    cd = 0.006 + 0.008 * cl**2 if cd is None else np.asarray(cd, dtype=float)
    n = len(alpha)
    return pd.DataFrame(
        {
            "alpha_deg": alpha,
            "cl": cl,
            "cd": cd,
            "cdp": cd / 3,
            "cm": np.full(n, -0.05),
            "xtr_top": np.full(n, 0.5),
            "xtr_bot": np.full(n, 0.9),
        }
    )


def test_clean_drops_nan_duplicates_and_nonpositive_cd():
    frame = polar_frame([0, 1, 2, 3, 4, 5, 6])
    frame.loc[1, "cm"] = np.nan
    frame.loc[3, "cd"] = 0.0
    frame.loc[5, "cd"] = -0.01
    repeated = frame.iloc[[4]].assign(cl=9.0)  # same angle again, later in the file
    kept, counts = clean_polar(pd.concat([frame, repeated], ignore_index=True))
    assert counts == {"nan": 1, "duplicate": 1, "nonpositive_cd": 2}
    assert kept["alpha_deg"].tolist() == [0, 2, 4, 6]
    assert kept.loc[kept["alpha_deg"] == 4, "cl"].item() == pytest.approx(0.66)  # first occurrence kept


def test_clean_sorts_by_angle_and_handles_infinity():
    frame = polar_frame([0, 1, 2, -1, -2])
    frame.loc[2, "cl"] = np.inf
    kept, counts = clean_polar(frame)
    assert counts["nan"] == 1 and kept["alpha_deg"].tolist() == [-2, -1, 0, 1]


def test_smooth_polar_has_no_outliers_even_with_stall_curvature():
    a = np.arange(-5, 15.5, 0.5)
    cl = 0.11 * (a + 2) - 0.004 * np.clip(a - 8, 0, None) ** 2  # soft stall
    frame = polar_frame(a, cl=cl)
    assert not flag_outliers(frame, SPEC).any()


@pytest.mark.parametrize("column, jump", [("cl", 0.15), ("cl", -0.08), ("cd", 1.4)])
def test_a_single_jump_is_flagged_and_only_it(column, jump):
    a = np.arange(-5, 15.5, 0.5)
    frame = polar_frame(a)
    i = 17
    if column == "cd":
        frame.loc[i, "cd"] *= jump
    else:
        frame.loc[i, "cl"] += jump
    mask = flag_outliers(frame, SPEC)
    assert mask.tolist() == [j == i for j in range(len(a))]


def test_small_wiggles_stay_below_the_absolute_floor():
    a = np.arange(-5, 15.5, 0.5)
    frame = polar_frame(a)
    frame.loc[10, "cl"] += 0.02  # < outlier_min_cl = 0.03: XFOIL's transition kinks are this size
    assert not flag_outliers(frame, SPEC).any()


def test_too_short_polar_is_not_judged():
    frame = polar_frame([0, 1, 2, 3])
    frame.loc[2, "cl"] += 1.0
    assert not flag_outliers(frame, SPEC).any()


def test_val_polars_are_seeded_and_spread():
    polars = [(a, r) for a in ("A", "B", "C", "D") for r in (3e5, 5e5, 8e5)]
    val = choose_val_polars(polars, 0.25, seed=42)
    assert val == choose_val_polars(polars, 0.25, seed=42)
    assert len(val) == 3
    assert len({a for a, _ in val}) == 3 and len({r for _, r in val}) == 3
    assert any(choose_val_polars(polars, 0.25, seed=s) != val for s in range(5))


def test_val_never_takes_every_training_polar():
    assert len(choose_val_polars([("A", 1.0), ("B", 1.0)], 0.9, seed=0)) == 1
    assert choose_val_polars([("A", 1.0)], 0.5, seed=0) == set()
    assert choose_val_polars([("A", 1.0), ("B", 1.0)], 0.0, seed=0) == set()


def test_splits_follow_test_re_and_val_comes_from_training_re():
    spec = DatasetConfig(
        name="t", airfoils=["NACA0012", "NACA2412"], re=[3e5, 5e5, 1e6], test_re=[1e6], val_fraction=0.25
    )
    table = pd.DataFrame(
        [(a, r, x) for a in spec.airfoils for r in spec.re for x in range(3)], columns=["airfoil", "re", "alpha_deg"]
    )
    split = assign_splits(table, spec, seed=1)
    assert (split[table["re"] == 1e6] == "test").all()
    assert (split[table["re"] != 1e6] != "test").all()
    val = table[split == "val"]
    assert len(val.groupby(["airfoil", "re"])) == 1 and len(val) == 3  # one whole polar
    assert split.tolist() == assign_splits(table, spec, seed=1).tolist()


def test_naca_codes_round_trip():
    assert naca4_params("NACA2412") == (0.02, 0.4, 0.12)
    assert naca4_params("naca 0012") == (0.0, 0.0, 0.12)
    assert naca4_code(0.02, 0.4, 0.12) == "NACA2412"
    assert naca4_code(0.0, 0.4, 0.09) == "NACA0009"
    for code in ("NACA1212", "NACA4412", "NACA6618"):
        assert naca4_code(*naca4_params(code)) == code


def test_family_sample_is_seeded_and_inside_the_space():
    family = FamilyConfig(n_airfoils=20, seed=3)
    codes = sample_family(family)
    assert codes == sample_family(FamilyConfig(n_airfoils=20, seed=3))
    assert codes != sample_family(FamilyConfig(n_airfoils=20, seed=4))
    assert 15 <= len(codes) <= 20 and len(set(codes)) == len(codes)
    for m, p, t in map(naca4_params, codes):
        assert 0 <= m <= 0.06 and 0.09 <= t <= 0.18 and (m == 0 or 0.2 <= p <= 0.6)
    cambers = {naca4_params(c)[0] for c in codes}
    assert len(cambers) >= 6  # the hypercube spreads over the camber levels


def test_alpha_grid_is_exact():
    grid = alphas(DatasetConfig(name="t", airfoils=["NACA0012"], re=[1e6]))
    assert len(grid) == 41 and grid[0] == -5 and grid[-1] == 15 and 7.5 in grid
