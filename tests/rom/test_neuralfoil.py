"""NeuralFoil on the dataset's own sections: NACA tables as before, a flapped table on the same flapped geometry."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

asb = pytest.importorskip("aerosandbox")
nf = pytest.importorskip("neuralfoil")

from aerorom.data.coordinates import read_coordinates  # noqa: E402
from aerorom.rom.neuralfoil import flapped_kulfan_parameters, kulfan_parameters, neuralfoil_predictions  # noqa: E402

ALPHA = np.array([0.0, 4.0, 8.0])  # deg: attached flow on the S1223 at every flap angle tested
RE = np.array([3e5, 5e5, 1e6])


def flapped_table(flap_deg: float) -> pd.DataFrame:
    """Three rows of a section table (the columns neuralfoil_predictions reads), the S1223 at ``flap_deg``."""
    return pd.DataFrame({"airfoil": "s1223", "flap_deg": flap_deg, "re": RE, "alpha_deg": ALPHA, "cl": 1.0, "cd": 0.01})


def s1223(flap_deg: float = 0.0):
    section = asb.Airfoil("s1223", coordinates=read_coordinates("s1223"))
    return section.add_control_surface(deflection=flap_deg, hinge_point_x=0.75) if flap_deg else section


def test_a_positive_deflection_moves_the_trailing_edge_down_as_in_xfoil():
    trailing_edge = s1223(10.0).coordinates[[0, -1], 1].mean()
    assert trailing_edge < s1223().coordinates[[0, -1], 1].mean() - 0.03  # 0.25 c x sin 10 deg = 0.043 c
    assert flapped_kulfan_parameters("s1223", 10.0)[1] > 2.0  # its chord line turned nose up: alpha + 2.5 deg


def test_a_flapped_table_at_flap_zero_is_predicted_as_the_undeflected_section():
    got = neuralfoil_predictions(flapped_table(0.0))
    undeflected = nf.get_aero_from_airfoil(s1223(), alpha=ALPHA, Re=RE, model_size="xlarge")
    # the same contour; the only difference is the unit reference chord (the file's chord is 1 to 2e-5)
    np.testing.assert_allclose(got["cl_pred"], undeflected["CL"], rtol=1e-4)
    np.testing.assert_allclose(got["cd_pred"], undeflected["CD"], rtol=1e-4)


def test_a_flapped_prediction_is_neuralfoils_own_frame_handling_on_xfoils_unit_chord():
    # get_aero_from_airfoil turns alpha and scales Re to the normalized chord as we do, but leaves CL, CD on it
    chord = flapped_kulfan_parameters("s1223", 10.0)[2]
    got = neuralfoil_predictions(flapped_table(10.0))
    own = nf.get_aero_from_airfoil(s1223(10.0), alpha=ALPHA, Re=RE, model_size="xlarge")
    assert 0.98 < chord < 0.99  # the flap shortens the leading edge -> trailing edge line by 1.3 %
    np.testing.assert_allclose(got["cl_pred"], own["CL"] * chord, rtol=1e-12)
    np.testing.assert_allclose(got["cd_pred"], own["CD"] * chord, rtol=1e-12)


def test_a_positive_flap_raises_cl_at_fixed_alpha_and_a_negative_one_lowers_it():
    cl = {flap: neuralfoil_predictions(flapped_table(flap))["cl_pred"].to_numpy() for flap in (-10.0, 0.0, 10.0)}
    # XFOIL at Re 4.87e5: +0.26 / -0.54 at 4 deg, +0.20 / -0.49 at 8 deg (the increment shrinks towards stall)
    assert np.all(cl[10.0] > cl[0.0] + 0.1) and np.all(cl[-10.0] < cl[0.0] - 0.3)


def test_a_naca_table_is_predicted_as_a_direct_call_on_its_kulfan_parameters():
    df = pd.DataFrame(
        {"airfoil": ["NACA2412", "NACA0012", "NACA2412"], "re": RE, "alpha_deg": ALPHA, "cl": 0.5, "cd": 0.01},
        index=[7, 3, 5],
    )
    got = neuralfoil_predictions(df, "xxxlarge")
    for airfoil, rows in (("NACA2412", [7, 5]), ("NACA0012", [3])):
        g = df.loc[rows]
        direct = nf.get_aero_from_kulfan_parameters(
            kulfan_parameters(airfoil), alpha=g["alpha_deg"].to_numpy(), Re=g["re"].to_numpy(), model_size="xxxlarge"
        )
        np.testing.assert_array_equal(got.loc[rows, "cl_pred"], np.ravel(direct["CL"]))
        np.testing.assert_array_equal(got.loc[rows, "cd_pred"], np.ravel(direct["CD"]))
    np.testing.assert_array_equal(got["cl_err"], got["cl_pred"] - df["cl"])
