"""Aero models behind one interface: the XFOIL table (truth), physics-only, and the PI-ROM."""

from __future__ import annotations

import importlib
import importlib.util

import numpy as np
import pandas as pd
import pytest

from aerorom.simulation.aero import AeroConfig, PhysicsAero, XfoilTableAero
from tests.helpers.sim import plant, rom_aero, xfoil_frame


def test_table_reproduces_every_xfoil_point():
    df = xfoil_frame()
    cl, cd = plant().coefficients(df["alpha_deg"], df["camber"], df["re"])
    assert np.allclose(cl, df["cl"], atol=1e-9) and np.allclose(cd, df["cd"], atol=1e-9)


def test_missing_points_are_filled_smoothly():
    df = xfoil_frame()
    drop = (df["camber"] == 0.02) & (df["re"] == 3e5) & (df["alpha_deg"].isin([4.0, 5.0]))
    table = XfoilTableAero().fit(df[~drop])
    assert table.n_filled_ >= 2
    cl, cd = table.coefficients([4.0, 5.0], 0.02, 3e5)
    assert np.allclose(cl, df[drop]["cl"], atol=0.03)
    assert np.allclose(cd, df[drop]["cd"], rtol=0.1)


def test_outlier_rows_are_ignored():
    df = xfoil_frame().copy()
    row = (df["camber"] == 0.0) & (df["re"] == 1e6) & (df["alpha_deg"] == 3.0)
    true_cl = float(df.loc[row, "cl"].iloc[0])
    df.loc[row, "cl"] = 9.0
    df.loc[row, "outlier"] = True
    cl, _ = XfoilTableAero().fit(df).coefficients(3.0, 0.0, 1e6)
    assert float(cl) == pytest.approx(true_cl, abs=0.03)


def test_interpolation_is_smooth_between_nodes():
    alpha = np.linspace(-4, 12, 321)
    cl, cd = plant().coefficients(alpha, 0.015, 6e5)
    slope = np.diff(cl) / np.diff(alpha)
    assert np.all(slope > 0.05)  # lift rises monotonically through the attached range
    assert np.max(np.abs(np.diff(slope))) < 0.01  # no kinks at the 1 deg nodes
    assert np.all(cd > 0)


def test_out_of_envelope_queries_are_clipped_and_flagged():
    table = plant()
    assert table.envelope["re"] == (3e5, 1e6)
    inside = table.in_envelope([0.0, 20.0, 5.0], [0.02, 0.02, 0.02], [5e5, 5e5, 3e6])
    assert inside.tolist() == [True, False, False]
    assert table.coefficients(20.0, 0.02, 5e5)[0] == pytest.approx(table.coefficients(15.0, 0.02, 5e5)[0])
    assert table.point(5.0, 0.02, 3e6) == pytest.approx(tuple(float(x) for x in table.coefficients(5.0, 0.02, 1e6)))


def test_nan_query_is_an_error():
    with pytest.raises(ValueError, match="alpha_deg=nan is not a valid query"):
        plant().coefficients(np.nan, 0.02, 5e5)
    with pytest.raises(ValueError, match="non-finite"):
        plant().point(1.0, float("nan"), 5e5)


def test_grid_query_equals_pointwise_query():
    a, c = np.linspace(-5, 15, 7), np.linspace(0, 0.04, 4)
    for model in (plant(), rom_aero()):
        cl, cd = model.coefficients_grid(a, c, 7e5)
        A, C = np.meshgrid(a, c, indexing="ij")
        cl2, cd2 = model.coefficients(A, C, np.full(A.shape, 7e5))
        assert np.allclose(cl, cl2) and np.allclose(cd, cd2)


def test_physics_and_rom_follow_the_table_in_the_attached_range():
    a = np.linspace(-3, 8, 12)
    truth_cl, _ = plant().coefficients(a, 0.02, 5e5)
    physics = PhysicsAero.fit(xfoil_frame())
    for model, tol in ((physics, 0.12), (rom_aero(), 0.08)):
        cl, cd = model.coefficients(a, 0.02, 5e5)
        assert np.max(np.abs(cl - truth_cl)) < tol, model.name
        assert np.all(cd > 0)


def test_table_errors_name_the_problem(tmp_path):
    with pytest.raises(ValueError, match="missing columns"):
        XfoilTableAero().fit(pd.DataFrame({"camber": [0.0], "re": [1e6]}))
    with pytest.raises(FileNotFoundError, match="processed table not found"):
        XfoilTableAero.from_csv(tmp_path / "none.csv")
    with pytest.raises(ValueError, match="aero.kind"):
        AeroConfig(kind="cfd")


def test_wing_table_is_the_plant_and_fills_its_sparse_lines():
    """The committed wing dataset: 13 cambers x 12 Re x alpha -8..20; XFOIL left three (camber, Re) lines with
    too few converged angles, which are filled from their Re neighbours and keep their own points."""
    from tests.helpers.sim import WING_CSV, wing_plant

    table = wing_plant()
    assert table.envelope == {"alpha_deg": (-8.0, 20.0), "camber": (0.0, 0.06), "re": (1.5e5, 2e6)}
    assert table.n_lines_from_neighbours_ == 3
    df = pd.read_csv(WING_CSV)
    line = df[(df["camber"] == 0.055) & (df["re"] == 385000.0) & ~df["outlier"]]
    cl, cd = table.coefficients(line["alpha_deg"], 0.055, 385000.0)
    assert np.allclose(cl, line["cl"], atol=1e-9) and np.allclose(cd, line["cd"], atol=1e-9)
    a = np.linspace(2.0, 12.0, 11)  # angles XFOIL did not converge on: between the neighbouring Re lines
    lo, hi = table.coefficients(a, 0.055, 304000.0)[0], table.coefficients(a, 0.055, 487000.0)[0]
    mid = table.coefficients(a, 0.055, 385000.0)[0]
    assert np.all(mid >= np.minimum(lo, hi) - 0.03) and np.all(mid <= np.maximum(lo, hi) + 0.03)


def test_rom_aero_loads_a_pirom_folder_and_refuses_an_empty_one(tmp_path):
    from aerorom.simulation.aero import RomAero
    from tests.helpers.sim import rom_dir

    assert RomAero.load(rom_dir()).envelope["re"] == (3e5, 1e6)
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="neither a PI-ROM"):
        RomAero.load(tmp_path / "empty")


@pytest.mark.parametrize("query", [(4.0, 0.02, 5e5), (25.0, 0.09, 2e7), (-30.0, -0.01, 0.0)])
def test_rom_aero_answers_one_point_as_its_array_path_does_inside_and_clipped_outside(query):
    """The float path of a single query (the curvature controller's regula-falsi step) gives the array path's
    answer to rounding, out-of-envelope queries (a standing start's Re of 0 too) at the envelope's nearest point."""
    from aerorom.simulation.aero import RomAero
    from tests.helpers.sim import rom_dir

    aero = RomAero.load(rom_dir())
    cl, cd = aero.coefficients(*(np.array([v]) for v in query))
    assert aero.point(*query) == pytest.approx((float(cl[0]), float(cd[0])), rel=1e-14, abs=0.0)
    with pytest.raises(ValueError, match="camber"):
        aero.point(4.0, float("nan"), 5e5)


def test_ensemble_folder_is_loaded_as_one_decider(tmp_path):
    from aerorom.rom import PIROM
    from aerorom.simulation.aero import RomAero
    from tests.helpers.sim import rom_dir

    ensemble = importlib.import_module("aerorom.rom.ensemble").PIROMEnsemble
    member = PIROM.load(rom_dir())
    ensemble([member, member]).save(tmp_path / "wing")
    aero = RomAero.load(tmp_path / "wing")
    single = RomAero.load(rom_dir())
    a = np.linspace(-5, 15, 9)
    assert np.allclose(aero.coefficients(a, 0.02, 5e5)[0], single.coefficients(a, 0.02, 5e5)[0], atol=1e-6)


def test_degraded_decider_has_the_asked_error_and_is_seeded():
    from aerorom.simulation.sensitivity import DegradedAero, model_error

    table = plant()
    biased = DegradedAero(table, cl_bias=0.1, cd_bias=-0.2)
    a = np.linspace(-5, 15, 9)
    cl, cd = biased.coefficients(a, 0.02, 5e5)
    cl0, cd0 = table.coefficients(a, 0.02, 5e5)
    assert np.allclose(cl, 1.1 * cl0, rtol=1e-12) and np.allclose(cd, 0.8 * cd0, rtol=1e-12)
    noisy, again = (DegradedAero(table, cl_noise=0.05, seed=3) for _ in range(2))
    grid = noisy.coefficients_grid(a, np.linspace(0, 0.04, 5), 7e5)
    A, C = np.meshgrid(a, np.linspace(0, 0.04, 5), indexing="ij")
    assert np.allclose(grid[0], noisy.coefficients(A, C, np.full(A.shape, 7e5))[0], atol=1e-12)
    assert np.array_equal(grid[0], again.coefficients_grid(a, np.linspace(0, 0.04, 5), 7e5)[0])
    err = model_error(noisy, table, {"alpha_deg": (-5, 15), "camber": (0, 0.04), "re": (3e5, 1e6)})
    assert 0.02 < err["cl_rmse"] < 0.1 and err["cd_rel_rmse"] == 0.0
