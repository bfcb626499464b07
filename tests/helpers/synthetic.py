"""Synthetic polars with known physics parameters, shared by the ROM tests (no tests in this module)."""

from __future__ import annotations

import numpy as np
import pandas as pd

ALPHAS = tuple(np.arange(-4.0, 12.5, 1.0))
TRUE_LIFT = {"a0": 6.1, "a1": 4.0, "b0": -0.002, "b1": -1.1}
TRUE_DRAG = {"g0": 0.02, "g1": 0.03, "g2": -0.001, "k0": 0.008, "k1": -0.05}


def synthetic_polars(
    cambers=(0.0, 0.01, 0.02, 0.04),
    res=(3e5, 5e5, 8e5),
    alphas=ALPHAS,
    nonlinear: float = 1.0,
    noise: float = 0.0,
    seed: int = 0,
) -> pd.DataFrame:
    """Exact physics baselines plus a smooth Re-dependent 'stall' term scaled by ``nonlinear``."""
    rng = np.random.default_rng(seed)
    a, c, r = (g.ravel() for g in np.meshgrid(alphas, cambers, res, indexing="ij"))
    p, q = TRUE_LIFT, TRUE_DRAG
    cl_lin = (p["a0"] + p["a1"] * c) * (np.radians(a) - (p["b0"] + p["b1"] * c))
    cd_lin = q["g0"] + q["g1"] * c + q["g2"] * np.log(r) + (q["k0"] + q["k1"] * c) * cl_lin**2
    stall = nonlinear * np.log1p(np.exp((a - 9.0 - 1e-6 * (r - 5e5)) / 1.5))
    cl = cl_lin - 0.05 * stall + noise * rng.standard_normal(a.size)
    cd = cd_lin * (1.0 + 0.3 * stall) + 0.1 * noise * rng.standard_normal(a.size)
    airfoil = np.array([f"NACA{int(round(x * 100))}412" if x > 0 else "NACA0012" for x in c])
    return pd.DataFrame({"airfoil": airfoil, "camber": c, "re": r, "alpha_deg": a, "cl": cl, "cd": cd})


# a PI-ROM that trains in about a second on synthetic_polars()
TINY = {"name": "tiny", "width": 8, "depth": 2, "epochs": 150, "lr": 0.01, "eval_every": 5}


def split_at_re(df: pd.DataFrame, re: float = 5e5) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(train, val) with the polars at ``re`` as validation."""
    val = df[df["re"] == re]
    return df.drop(val.index), val


# a flapped section's parameters: thin-airfoil flap theory with a viscous effectiveness eta (rom.baseline's module doc)
TRUE_FLAP = {"a0": 6.3, "a1": -1.5, "b0": -0.12, "eta": 0.8, "hinge_x": 0.75}
TRUE_FLAP_DRAG = {"g0": 0.03, "g1": 0.01, "g2": -0.0015, "k0": 0.006, "k1": 0.01, "g3": 0.15}


def synthetic_flapped_polars(
    flaps=(-10.0, -5.0, 0.0, 5.0, 10.0, 20.0),
    res=(3e5, 5e5, 8e5),
    alphas=ALPHAS,
    nonlinear: float = 1.0,
) -> pd.DataFrame:
    """One section's polars at several flap angles [deg]: the exact flapped baseline plus a smooth 'stall' term
    scaled by ``nonlinear``; the table's columns are a flapped dataset's (``flap_deg``, one camber)."""
    from aerorom.rom.baseline import flap_effectiveness

    a, d, r = (g.ravel() for g in np.meshgrid(alphas, flaps, res, indexing="ij"))
    p, q = TRUE_FLAP, TRUE_FLAP_DRAG
    s = np.radians(d)
    tau = flap_effectiveness(p["hinge_x"])
    cl_lin = (p["a0"] + p["a1"] * s) * (np.radians(a) - (p["b0"] - p["eta"] * tau * s))
    cd_lin = q["g0"] + q["g1"] * s + q["g2"] * np.log(r) + (q["k0"] + q["k1"] * s) * cl_lin**2 + q["g3"] * s**2
    stall = nonlinear * np.log1p(np.exp((a + 0.2 * d - 9.0) / 1.5))
    return pd.DataFrame(
        {
            "airfoil": "s1223",
            "camber": 0.087,
            "flap_deg": d,
            "re": r,
            "alpha_deg": a,
            "cl": cl_lin - 0.05 * stall,
            "cd": cd_lin * (1.0 + 0.3 * stall),
        }
    )
