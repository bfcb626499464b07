"""NeuralFoil (the public neural surrogate of XFOIL) on the same points, for comparison."""

from __future__ import annotations

import re

import numpy as np
import pandas as pd

from aerorom.data.tables import FLAP_COLUMN
from aerorom.data.xfoil import DEFAULT_HINGE_X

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


def flapped_kulfan_parameters(
    airfoil: str, flap_deg: float, hinge_x: float = DEFAULT_HINGE_X
) -> tuple[dict, float, float]:
    """Kulfan parameters of the coordinate section ``airfoil`` (:func:`aerorom.data.coordinates.read_coordinates`)
    with a plain flap, and the frame NeuralFoil sees it in.

    Parameters
    ----------
    airfoil : str
        A coordinate section: UIUC database name (``"s1223"``) or coordinate file.
    flap_deg : float
        Flap deflection [deg], positive trailing edge down (aerosandbox's convention is XFOIL's: no sign change).
    hinge_x : float
        Hinge [x/c].

    Returns
    -------
    tuple
        ``(kulfan, turn, chord)``: the Kulfan parameters of the flapped contour, which aerosandbox fits after
        rotating and scaling it so its leading edge -> trailing edge line is a unit chord along x; the angle [deg]
        that line lies below the section's own x axis (add it to an XFOIL angle of attack); and its length
        [chords of the unflapped section] (multiply Re, CL and CD by it: XFOIL's Re and coefficients refer to the
        unit length of the coordinates, ``xfoil_doc.txt`` "Units").

    Notes
    -----
    The flap is aerosandbox's geometric ``Airfoil.add_control_surface``, not NeuralFoil's empirical
    ``control_surfaces=`` shortcut. Unlike XFOIL's ``FLAP`` at y/t = 0.5, aerosandbox (4.2) hinges not on the camber
    line but on the surface inside the bend (the lower one for a positive deflection), half the local thickness
    (0.0136 chord on the S1223 at x/c 0.75) from XFOIL's hinge; it leaves a straight segment where XFOIL fills an
    arc. At +-10 deg the trailing edge lands 0.0024 chord aft of XFOIL's, at 25 deg 0.0058; NeuralFoil on XFOIL's
    own flapped panels scores the same on the section's test split (CL MAE 0.073 against 0.072 here).
    """
    import aerosandbox as asb

    from aerorom.data.coordinates import read_coordinates

    section = asb.Airfoil(name=airfoil, coordinates=read_coordinates(airfoil))
    flapped = section.add_control_surface(deflection=flap_deg, hinge_point_x=hinge_x)
    frame = flapped.normalize(return_dict=True)  # the rotation and scaling to_kulfan_airfoil applies
    return (
        flapped.to_kulfan_airfoil().kulfan_parameters,
        float(frame["rotation_angle"]),
        1 / float(frame["scale_factor"]),
    )


def neuralfoil_predictions(
    df: pd.DataFrame, model_size: str = "xlarge", hinge_x: float = DEFAULT_HINGE_X
) -> pd.DataFrame:
    """NeuralFoil CL/CD for every row (Ncrit 9): the public surrogate to compare against.

    Parameters
    ----------
    df : pandas.DataFrame
        A processed table: ``airfoil``, ``alpha_deg`` [deg], ``re`` [-], ``cl``, ``cd``. Without a ``flap_deg``
        column the airfoils are NACA labels (:func:`kulfan_parameters`); with one [deg, + trailing edge down] each
        (airfoil, flap_deg) is a coordinate section with that flap (:func:`flapped_kulfan_parameters`).
    model_size : str
        NeuralFoil's net (``"xlarge"``, ``"xxxlarge"``, ...).
    hinge_x : float
        Flap hinge [x/c] of a flapped table.

    Returns
    -------
    pandas.DataFrame
        ``df`` with ``cl_pred``, ``cd_pred`` and the errors ``cl_err``, ``cd_err`` (prediction - XFOIL).
    """
    import neuralfoil as nf

    from aerorom.rom.evaluation import with_predictions

    flapped = FLAP_COLUMN in df.columns
    cl, cd = pd.Series(np.nan, index=df.index), pd.Series(np.nan, index=df.index)
    for key, g in df.groupby(["airfoil", FLAP_COLUMN] if flapped else ["airfoil"]):
        # a NACA section is already XFOIL's unit chord along x: no turn, chord 1 (the numbers as before flaps)
        kulfan, turn, chord = (
            flapped_kulfan_parameters(key[0], key[1], hinge_x) if flapped else (kulfan_parameters(key[0]), 0.0, 1.0)
        )
        res = nf.get_aero_from_kulfan_parameters(
            kulfan,
            alpha=g["alpha_deg"].to_numpy(float) + turn,
            Re=g["re"].to_numpy(float) * chord,
            n_crit=9.0,
            model_size=model_size,
        )
        cl[g.index] = np.asarray(res["CL"], dtype=float).ravel() * chord
        cd[g.index] = np.asarray(res["CD"], dtype=float).ravel() * chord
    return with_predictions(df, cl, cd)
