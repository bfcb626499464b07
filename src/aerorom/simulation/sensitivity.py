"""A decider of controlled accuracy: how accurate must the ROM be? (benchmarks/lap_sensitivity.py laps with it)

:class:`DegradedAero` wraps a model (normally the plant: the XFOIL table) and answers
``CL (1 + cl_bias) + cl_noise * e_CL`` and ``CD (1 + cd_bias) + cd_noise * e_CD``, where ``e`` is a seeded, smooth,
unit-RMS random field over the (normalised) envelope: a fixed error function of the query, as a trained ROM's
error is, rather than white noise per call (which would make the controllers dither and the inversion ill-posed).
:func:`model_error` measures a model against the truth on a grid of the actuator's range.
"""

from __future__ import annotations

import math

import numpy as np

from aerorom.simulation.aero import AeroModel, shape_input

FIELD_MODES = 12  # cosines in the random error field
FIELD_WAVENUMBER = 2.0 * math.pi  # rad per envelope width (std of the random wavenumbers): ~1 wave per envelope


class DegradedAero(AeroModel):
    """A model with a known error: relative bias plus a seeded smooth random error, on CL and CD separately."""

    name = "degraded"

    def __init__(
        self,
        base: AeroModel,
        cl_bias: float = 0.0,
        cd_bias: float = 0.0,
        cl_noise: float = 0.0,
        cd_noise: float = 0.0,
        seed: int = 0,
    ):
        for key, value in (("cl_noise", cl_noise), ("cd_noise", cd_noise)):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{key} must be a finite number >= 0, got {value}")
        for key, value in (("cl_bias", cl_bias), ("cd_bias", cd_bias)):
            if not (math.isfinite(value) and value > -1):
                raise ValueError(f"{key} must be a finite number > -1, got {value}")
        self.base = base
        self.envelope = dict(base.envelope)
        self.cl_bias, self.cd_bias, self.cl_noise, self.cd_noise = cl_bias, cd_bias, cl_noise, cd_noise
        rng = np.random.default_rng(seed)
        self._k = rng.normal(size=(2, FIELD_MODES, 3)) * FIELD_WAVENUMBER
        self._phase = rng.uniform(0.0, 2.0 * math.pi, size=(2, FIELD_MODES))
        e, shape = self.envelope, shape_input(base)
        self._lo = np.array([e["alpha_deg"][0], e[shape][0], math.log(e["re"][0])])
        span = np.array([e["alpha_deg"][1], e[shape][1], math.log(e["re"][1])]) - self._lo
        self._span = np.where(span > 0, span, 1.0)

    def error_field(self, which: int, a, c, r) -> np.ndarray:
        """The unit-RMS random error (which: 0 CL, 1 CD) at in-envelope queries."""
        x = np.stack([np.asarray(a, float), np.asarray(c, float), np.log(np.asarray(r, float))], axis=-1)
        x = (x - self._lo) / self._span
        arg = x @ self._k[which].T + self._phase[which]
        return math.sqrt(2.0 / FIELD_MODES) * np.cos(arg).sum(axis=-1)

    def _degrade(self, cl, cd, a, c, r):
        cl = np.asarray(cl, float) * (1.0 + self.cl_bias)
        cd = np.asarray(cd, float) * (1.0 + self.cd_bias)
        if self.cl_noise:
            cl = cl + self.cl_noise * self.error_field(0, a, c, r)
        if self.cd_noise:
            cd = cd + self.cd_noise * self.error_field(1, a, c, r)
        return cl, np.maximum(cd, 1e-5)

    def _predict(self, a, c, r):
        cl, cd = self.base._predict(a, c, r)
        return self._degrade(cl, cd, a, c, r)

    def coefficients_grid(self, alphas: np.ndarray, shapes: np.ndarray, re: float):
        cl, cd = self.base.coefficients_grid(alphas, shapes, re)
        a, c = np.meshgrid(alphas, shapes, indexing="ij")
        return self._degrade(cl, cd, *self.clip(a, c, np.full(a.shape, float(re))))


def model_error(model: AeroModel, truth: AeroModel, box: dict[str, tuple[float, float]], n: int = 9) -> dict:
    """The model's error against the truth on an n^3 grid of a box (the actuator's range at the circuits' Re; its
    keys the truth's inputs): RMS and max |CL error|, RMS relative CD error."""
    a, c, r = np.meshgrid(
        np.linspace(*box["alpha_deg"], n),
        np.linspace(*box[shape_input(truth)], n),
        np.geomspace(*box["re"], n),
        indexing="ij",
    )
    cl_m, cd_m = model.coefficients(a, c, r)
    cl_t, cd_t = truth.coefficients(a, c, r)
    return {
        "cl_rmse": float(np.sqrt(np.mean((cl_m - cl_t) ** 2))),
        "cl_max_abs": float(np.max(np.abs(cl_m - cl_t))),
        "cd_rel_rmse": float(np.sqrt(np.mean(((cd_m - cd_t) / cd_t) ** 2))),
    }
