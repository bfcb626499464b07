"""NeuralFoil (the public neural surrogate of XFOIL) on the same points, for comparison."""

from __future__ import annotations

import re

import numpy as np
import pandas as pd

# NeuralFoil sizes the evaluation scores beside the ROM: its default-accuracy large net and its largest one.
COMPARED_SIZES = ("xlarge", "xxxlarge")


def neuralfoil_available() -> bool:
    try:
        import aerosandbox  # noqa: F401
        import neuralfoil  # noqa: F401
    except ImportError:
        return False
    return True


def kulfan_parameters(airfoil: str) -> dict:
    """Kulfan (CST) parameters of the section XFOIL analysed for ``airfoil`` (any NACA 4-digit label, fractional
    cambers such as ``NACA1.5412`` included).

    Built from :func:`aerorom.data.naca.coordinates_for`, XFOIL's own NACA construction, not from aerosandbox's
    name lookup (``asb.Airfoil("naca2412")``), whose textbook geometry (thickness normal to the camber line, closed
    trailing edge) differs from XFOIL's and roughly doubles NeuralFoil's error against these polars.
    """
    import aerosandbox as asb

    from aerorom.data.naca import coordinates_for

    symmetric = re.fullmatch(r"NACA0+(?:\.0+)?[1-9](\d\d)", airfoil)  # "NACA0412": no camber, so no position
    label = f"NACA00{symmetric.group(1)}" if symmetric else airfoil
    return asb.Airfoil(name=airfoil, coordinates=coordinates_for(label)).to_kulfan_airfoil().kulfan_parameters


def neuralfoil_predictions(df: pd.DataFrame, model_size: str = "xlarge") -> pd.DataFrame:
    """NeuralFoil CL/CD for every row (by airfoil name, Ncrit 9): the public surrogate to compare against."""
    import neuralfoil as nf

    out = df.copy()
    out["cl_pred"], out["cd_pred"] = np.nan, np.nan
    for airfoil, g in df.groupby("airfoil"):
        res = nf.get_aero_from_kulfan_parameters(
            kulfan_parameters(airfoil),
            alpha=g["alpha_deg"].to_numpy(float),
            Re=g["re"].to_numpy(float),
            n_crit=9.0,
            model_size=model_size,
        )
        out.loc[g.index, "cl_pred"] = np.asarray(res["CL"], dtype=float).ravel()
        out.loc[g.index, "cd_pred"] = np.asarray(res["CD"], dtype=float).ravel()
    out["cl_err"], out["cd_err"] = out["cl_pred"] - out["cl"], out["cd_pred"] - out["cd"]
    return out
