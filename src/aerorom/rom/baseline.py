"""Physics baselines for 2D airfoil coefficients, fitted by least squares.

The residual network only has to learn what these miss, so they carry the trends that must extrapolate
(linear lift in the attached range, drag falling with log Re). Both are written so that the fit is a small,
well-posed least-squares problem:

- lift (thin-airfoil, parameterised by camber ``c``; ``alpha`` in radians):
  ``CL = (a0 + a1*c) * (alpha - (b0 + b1*c))``
- drag (parameterised drag polar, ``CL`` the physics lift):
  ``CD = g0 + g1*c + g2*ln(Re) + (k0 + k1*c) * CL**2``

A flapped section (``hinge_x`` given) has the flap deflection ``d`` [rad] as its shape instead of the camber:
thin-airfoil flap theory shifts the zero-lift angle by ``-tau(E) * d``, with flap-chord ratio ``E = 1 - hinge_x`` and
effectiveness ``tau = 1 - (theta_h - sin theta_h) / pi``, ``cos theta_h = 2E - 1`` (0.61 at E = 0.25); a viscous
flap is less effective, so the shift is ``-eta * tau * d`` with ``eta`` fitted:

- lift: ``CL = (a0 + a1*d) * (alpha - (b0 - eta*tau*d))``
- drag: ``CD = g0 + g1*d + g2*ln(Re) + (k0 + k1*d) * CL**2 + g3*d**2`` (a flap either way adds profile drag)
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.optimize import least_squares

LIFT_PARAMS = ("a0", "a1", "b0", "b1")  # lift-curve slope a0 + a1*c [1/rad], zero-lift angle b0 + b1*c [rad]
DRAG_PARAMS = ("g0", "g1", "g2", "k0", "k1")  # zero-lift drag g0 + g1*c + g2*ln(Re), factor k0 + k1*c
FLAP_LIFT_PARAMS = ("a0", "a1", "b0", "eta")  # a flapped section's: b1 = -eta * tau
FLAP_DRAG_PARAMS = (*DRAG_PARAMS, "g3")
_DEG = math.pi / 180.0


def flap_effectiveness(hinge_x: float) -> float:
    """Thin-airfoil flap effectiveness ``tau = -d(alpha_0)/d(delta)`` of a plain flap hinged at ``hinge_x`` [x/c]:
    ``1 - (theta_h - sin theta_h) / pi`` with ``cos theta_h = 2E - 1``, ``E = 1 - hinge_x`` the flap-chord ratio."""
    if not 0.0 < hinge_x < 1.0:
        raise ValueError(f"hinge_x={hinge_x!r} must lie inside the chord, in (0, 1)")
    theta = math.acos(2.0 * (1.0 - hinge_x) - 1.0)
    return 1.0 - (theta - math.sin(theta)) / math.pi


def _finite_1d(name: str, value) -> np.ndarray:
    arr = np.asarray(value, dtype=float).ravel()
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return arr


class PhysicsBaseline:
    """Thin-airfoil lift + drag-polar baseline (scikit-learn style: ``fit`` then ``predict``).

    ``attached_alpha_deg`` is the angle range used for the fit: the formulas describe attached flow, so stalled
    points would only bias the slope; the residual network handles the rest. With ``hinge_x`` [x/c] the section is
    one flapped airfoil and its shape input is the flap deflection [deg] (thin-airfoil flap theory, module doc).
    """

    def __init__(self, attached_alpha_deg: tuple[float, float] = (-5.0, 10.0), hinge_x: float | None = None):
        lo, hi = float(attached_alpha_deg[0]), float(attached_alpha_deg[1])
        if not lo < hi:
            raise ValueError(f"attached_alpha_deg must be an increasing pair, got {attached_alpha_deg}")
        self.attached_alpha_deg = (lo, hi)
        self.hinge_x = None if hinge_x is None else float(hinge_x)
        self.tau = None if hinge_x is None else flap_effectiveness(float(hinge_x))
        # the shape in the formulas: camber as it is, a flap angle in radians (thin-airfoil theory's unit)
        self._scale = 1.0 if hinge_x is None else _DEG
        self.shape = "camber" if hinge_x is None else "flap_deg"
        # a0 a1 b0 b1 g0 g1 g2 k0 k1, as one flat tuple (b1 = -eta * tau for a flap), and the flap's g3
        self.params: tuple[float, ...] | None = None
        self.g3 = 0.0

    @property
    def eta(self) -> float:
        """The fitted viscous flap effectiveness: the share of thin-airfoil theory's zero-lift shift attained."""
        if self.tau is None:
            raise AttributeError("eta: this baseline has no flap (hinge_x is None)")
        return -self._fitted()[3] / self.tau

    def fit(self, alpha_deg, shape, re, cl, cd) -> PhysicsBaseline:
        """Least squares on the points in ``attached_alpha_deg``; ``shape`` is the camber [-] or, with ``hinge_x``,
        the flap deflection [deg]."""
        alpha_deg, shape, re = (
            _finite_1d(n, v) for n, v in (("alpha_deg", alpha_deg), (self.shape, shape), ("re", re))
        )
        camber = shape * self._scale
        cl, cd = _finite_1d("cl", cl), _finite_1d("cd", cd)
        n = alpha_deg.size
        if not (camber.size == re.size == cl.size == cd.size == n):
            raise ValueError(f"alpha_deg, {self.shape}, re, cl and cd must have the same length")
        if np.any(re <= 0):
            raise ValueError("re must be positive")
        lo, hi = self.attached_alpha_deg
        mask = (alpha_deg >= lo) & (alpha_deg <= hi)
        if np.unique(camber[mask]).size < 2:
            raise ValueError(
                f"physics fit needs at least two distinct {self.shape} values in the attached range "
                f"{self.attached_alpha_deg} deg ({self.shape} terms are otherwise not identifiable)"
            )
        if np.unique(re[mask]).size < 2:
            raise ValueError("physics fit needs at least two distinct Reynolds numbers (ln Re term)")
        a, c = np.radians(alpha_deg[mask]), camber[mask]
        lift = _fit_lift(a, c, cl[mask])
        drag = _fit_drag(c, re[mask], _lift(lift, alpha_deg[mask], c), cd[mask], squared=self.tau is not None)
        self.params, self.g3 = (*lift, *drag[:5]), (drag[5] if len(drag) > 5 else 0.0)
        return self

    def _fitted(self) -> tuple[float, ...]:
        if self.params is None:
            raise RuntimeError("PhysicsBaseline is not fitted; call fit() or from_dict() first")
        return self.params

    def predict(self, alpha_deg, shape, re) -> tuple[np.ndarray, np.ndarray]:
        """(CL, CD) at ``alpha_deg`` [deg], the shape (camber [-] or flap deflection [deg]) and ``re`` [-]."""
        params = self._fitted()
        g0, g1, g2, k0, k1 = params[4:]
        camber = np.asarray(shape, dtype=float)
        if self.tau is not None:
            camber = camber * self._scale
        cl = _lift(params, alpha_deg, camber)
        cd = g0 + g1 * camber + g2 * np.log(re) + (k0 + k1 * camber) * np.square(cl)
        return cl, (cd + self.g3 * np.square(camber) if self.tau is not None else cd)

    def predict_scalar_log(self, alpha_deg: float, shape: float, log_re: float) -> tuple[float, float]:
        """``predict`` on Python floats, without NumPy call overhead (the control loop's path), given ln(Re): its
        caller needs ln Re itself (one logarithm, not two)."""
        a0, a1, b0, b1, g0, g1, g2, k0, k1 = self._fitted()
        s = shape * self._scale
        cl = (a0 + a1 * s) * (alpha_deg * _DEG - (b0 + b1 * s))
        return cl, g0 + g1 * s + g2 * log_re + (k0 + k1 * s) * cl * cl + self.g3 * s * s

    def to_dict(self) -> dict:
        params = self._fitted()
        if self.tau is None:
            lift, drag = dict(zip(LIFT_PARAMS, params[:4])), dict(zip(DRAG_PARAMS, params[4:]))
            return {"attached_alpha_deg": list(self.attached_alpha_deg), "lift": lift, "drag": drag}
        return {
            "attached_alpha_deg": list(self.attached_alpha_deg),
            "flap": {"hinge_x": self.hinge_x, "tau": self.tau},
            "lift": dict(zip(FLAP_LIFT_PARAMS, (*params[:3], self.eta))),
            "drag": dict(zip(FLAP_DRAG_PARAMS, (*params[4:], self.g3))),
        }

    @classmethod
    def from_dict(cls, data: dict) -> PhysicsBaseline:
        try:
            flap = data.get("flap")
            obj = cls(tuple(data["attached_alpha_deg"]), None if flap is None else float(flap["hinge_x"]))
            drag = [float(data["drag"][k]) for k in (DRAG_PARAMS if flap is None else FLAP_DRAG_PARAMS)]
            if obj.tau is None:
                lift = [float(data["lift"][k]) for k in LIFT_PARAMS]
            else:
                a0, a1, b0, eta = (float(data["lift"][k]) for k in FLAP_LIFT_PARAMS)
                lift = [a0, a1, b0, -eta * obj.tau]
                obj.g3 = drag.pop()
            obj.params = (*lift, *drag)
        except (KeyError, TypeError, AttributeError) as exc:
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


def _fit_drag(
    camber: np.ndarray, re: np.ndarray, cl_phys: np.ndarray, cd: np.ndarray, squared: bool = False
) -> tuple[float, ...]:
    """g0, g1, g2, k0, k1 (and g3, the shape's square, with ``squared``) by linear least squares."""
    cl2 = cl_phys**2
    columns = [np.ones_like(camber), camber, np.log(re), cl2, camber * cl2] + ([camber**2] if squared else [])
    design = np.column_stack(columns)
    p, *_ = np.linalg.lstsq(design, cd, rcond=None)
    return tuple(map(float, p))
