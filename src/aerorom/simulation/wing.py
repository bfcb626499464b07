"""Finite-span (lifting-line) correction of 2D section coefficients.

A rear wing has a small aspect ratio, so its lift slope is well below the 2D section's and it pays induced drag.
Prandtl's lifting line gives both: CL_alpha_3D = CL_alpha_2D / (1 + CL_alpha_2D / (pi e AR)) and
CD_i = CL^2 / (pi e AR). The correction is applied as a factor on the 2D lift (which keeps the section's zero-lift
angle and its stall shape) plus the induced drag on top of the section drag.
"""

from __future__ import annotations

import math

import numpy as np

THIN_AIRFOIL_LIFT_SLOPE = 2.0 * math.pi  # per radian


def lift_slope_factor(
    aspect_ratio: float, span_efficiency: float, cl_alpha_2d: float = THIN_AIRFOIL_LIFT_SLOPE
) -> float:
    """CL_alpha_3D / CL_alpha_2D from lifting-line theory (< 1, tends to 1 as AR grows)."""
    if not (aspect_ratio > 0 and span_efficiency > 0 and cl_alpha_2d > 0):
        raise ValueError(
            f"finite-span correction needs positive aspect_ratio, span_efficiency and cl_alpha_2d; got "
            f"{aspect_ratio}, {span_efficiency}, {cl_alpha_2d}"
        )
    return 1.0 / (1.0 + cl_alpha_2d / (math.pi * span_efficiency * aspect_ratio))


def finite_span(
    cl_2d, cd_2d, aspect_ratio: float, span_efficiency: float, cl_alpha_2d: float = THIN_AIRFOIL_LIFT_SLOPE
):
    """Wing (3D) CL and CD from section (2D) CL and CD: reduced lift, section drag plus induced drag."""
    factor = lift_slope_factor(aspect_ratio, span_efficiency, cl_alpha_2d)
    cl_3d = np.asarray(cl_2d, dtype=float) * factor
    cd_3d = np.asarray(cd_2d, dtype=float) + cl_3d**2 / (math.pi * span_efficiency * aspect_ratio)
    return cl_3d, cd_3d
