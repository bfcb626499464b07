"""Physics baselines for 2D airfoil coefficients, fitted by least squares.

The residual network only has to learn what these miss, so they carry the trends that must extrapolate
(linear lift in the attached range, drag falling with log Re). Both are written so that the fit is a small,
well-posed least-squares problem:

- lift (thin-airfoil, parameterised by camber ``c``; ``alpha`` in radians):
  ``CL = (a0 + a1*c) * (alpha - (b0 + b1*c))``
- drag (parameterised drag polar, ``CL`` the physics lift):
  ``CD = g0 + g1*c + g2*ln(Re) + (k0 + k1*c) * CL**2``
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.optimize import least_squares

LIFT_PARAMS = ("a0", "a1", "b0", "b1")  # lift-curve slope a0 + a1*c [1/rad], zero-lift angle b0 + b1*c [rad]
DRAG_PARAMS = ("g0", "g1", "g2", "k0", "k1")  # zero-lift drag g0 + g1*c + g2*ln(Re), factor k0 + k1*c
_DEG = math.pi / 180.0


def _finite_1d(name: str, value) -> np.ndarray:
    arr = np.asarray(value, dtype=float).ravel()
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return arr


class PhysicsBaseline:
    """Thin-airfoil lift + drag-polar baseline (scikit-learn style: ``fit`` then ``predict``).

    ``attached_alpha_deg`` is the angle range used for the fit: the formulas describe attached flow, so stalled
    points would only bias the slope; the residual network handles the rest.
    """

    def __init__(self, attached_alpha_deg: tuple[float, float] = (-5.0, 10.0)):
        lo, hi = float(attached_alpha_deg[0]), float(attached_alpha_deg[1])
        if not lo < hi:
            raise ValueError(f"attached_alpha_deg must be an increasing pair, got {attached_alpha_deg}")
        self.attached_alpha_deg = (lo, hi)
        self.params: tuple[float, ...] | None = None  # LIFT_PARAMS then DRAG_PARAMS, as one flat tuple

    def fit(self, alpha_deg, camber, re, cl, cd) -> PhysicsBaseline:
        alpha_deg, camber, re = (
            _finite_1d(n, v) for n, v in (("alpha_deg", alpha_deg), ("camber", camber), ("re", re))
        )
        cl, cd = _finite_1d("cl", cl), _finite_1d("cd", cd)
        n = alpha_deg.size
        if not (camber.size == re.size == cl.size == cd.size == n):
            raise ValueError("alpha_deg, camber, re, cl and cd must have the same length")
        if np.any(re <= 0):
            raise ValueError("re must be positive")
        lo, hi = self.attached_alpha_deg
        mask = (alpha_deg >= lo) & (alpha_deg <= hi)
        if np.unique(camber[mask]).size < 2:
            raise ValueError(
                "physics fit needs at least two distinct camber values in the attached range "
                f"{self.attached_alpha_deg} deg (camber terms are otherwise not identifiable)"
            )
        if np.unique(re[mask]).size < 2:
            raise ValueError("physics fit needs at least two distinct Reynolds numbers (ln Re term)")
        a, c = np.radians(alpha_deg[mask]), camber[mask]
        lift = _fit_lift(a, c, cl[mask])
        self.params = (*lift, *_fit_drag(c, re[mask], _lift(lift, alpha_deg[mask], c), cd[mask]))
        return self

    def _fitted(self) -> tuple[float, ...]:
        if self.params is None:
            raise RuntimeError("PhysicsBaseline is not fitted; call fit() or from_dict() first")
        return self.params

    def predict(self, alpha_deg, camber, re) -> tuple[np.ndarray, np.ndarray]:
        params = self._fitted()
        g0, g1, g2, k0, k1 = params[4:]
        camber = np.asarray(camber, dtype=float)
        cl = _lift(params, alpha_deg, camber)
        return cl, g0 + g1 * camber + g2 * np.log(re) + (k0 + k1 * camber) * np.square(cl)

    def predict_scalar_log(self, alpha_deg: float, camber: float, log_re: float) -> tuple[float, float]:
        """``predict`` on Python floats, without NumPy call overhead (the control loop's path), given ln(Re): its
        caller needs ln Re itself (one logarithm, not two)."""
        a0, a1, b0, b1, g0, g1, g2, k0, k1 = self._fitted()
        cl = (a0 + a1 * camber) * (alpha_deg * _DEG - (b0 + b1 * camber))
        return cl, g0 + g1 * camber + g2 * log_re + (k0 + k1 * camber) * cl * cl

    def to_dict(self) -> dict:
        params = self._fitted()
        return {
            "attached_alpha_deg": list(self.attached_alpha_deg),
            "lift": dict(zip(LIFT_PARAMS, params[:4])),
            "drag": dict(zip(DRAG_PARAMS, params[4:])),
        }

    @classmethod
    def from_dict(cls, data: dict) -> PhysicsBaseline:
        try:
            obj = cls(tuple(data["attached_alpha_deg"]))
            lift = [float(data["lift"][k]) for k in LIFT_PARAMS]
            obj.params = (*lift, *(float(data["drag"][k]) for k in DRAG_PARAMS))
        except (KeyError, TypeError) as exc:
            raise ValueError(f"malformed physics parameters: missing or bad entry {exc}") from None
        return obj


def _lift(params: Sequence[float], alpha_deg, camber) -> np.ndarray:
    a0, a1, b0, b1 = params[:4]
    camber = np.asarray(camber, dtype=float)
    return (a0 + a1 * camber) * (np.radians(alpha_deg) - (b0 + b1 * camber))


def _fit_lift(alpha_rad: np.ndarray, camber: np.ndarray, cl: np.ndarray) -> tuple[float, ...]:
    """Bilinear model: start from the equivalent linear regression, then refine the 4 parameters exactly."""
    # CL = a0*a + a1*c*a - a0*b0 - (a0*b1 + a1*b0)*c - a1*b1*c^2 : linear in 5 coefficients.
    design = np.column_stack([alpha_rad, camber * alpha_rad, np.ones_like(camber), camber, camber**2])
    p, *_ = np.linalg.lstsq(design, cl, rcond=None)
    a0, a1 = p[0], p[1]
    if abs(a0) < 1e-9:
        raise ValueError("lift data show no lift-curve slope; cannot fit the thin-airfoil baseline")
    b0 = -p[2] / a0
    b1 = (-p[3] - a1 * b0) / a0

    def residual(theta):
        return (theta[0] + theta[1] * camber) * (alpha_rad - (theta[2] + theta[3] * camber)) - cl

    sol = least_squares(residual, x0=[a0, a1, b0, b1], method="lm", xtol=1e-14, ftol=1e-14)
    return tuple(map(float, sol.x))


def _fit_drag(camber: np.ndarray, re: np.ndarray, cl_phys: np.ndarray, cd: np.ndarray) -> tuple[float, ...]:
    cl2 = cl_phys**2
    design = np.column_stack([np.ones_like(camber), camber, np.log(re), cl2, camber * cl2])
    p, *_ = np.linalg.lstsq(design, cd, rcond=None)
    return tuple(map(float, p))
