"""Queries of a section model: the one input check of ``(alpha_deg, shape, re)`` and the one envelope.

A *section model* answers 2D lift and drag coefficients for an angle of attack [deg], a shape and a Reynolds number
[-]. The shape is the NACA family's camber [fraction of chord] (:data:`INPUT_NAMES`), or the flap deflection [deg,
+ trailing edge down] of one flapped section (:data:`FLAP_INPUT_NAMES`; its camber is the section's own). The
PI-ROM and the simulation's aero adapters (XFOIL table, physics baseline) all satisfy :class:`SectionModel`, so a
controller can decide with any of them.

The *envelope* is the box of the data a model was fitted on: ``{"alpha_deg": (lo, hi), "camber": (lo, hi),
"re": (lo, hi)}`` (``"flap_deg"`` in place of ``"camber"`` for a flapped section); its keys name the model's
inputs (:func:`input_names`). Outside it a network extrapolates (alpha 89 deg gave CL 8.3, L/D 19,000), so a
prediction there is never returned unannounced: :class:`EnvelopePolicy` gives the PI-ROM and its ensemble ``predict(...,
outside=...)`` with the policies of :data:`OUTSIDE_POLICIES` (default ``"raise"``) and counts every query answered
outside (``outside_count``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Protocol, runtime_checkable

import numpy as np
import pandas as pd

from aerorom.data.tables import FLAP_COLUMN, FLAP_QUERY_COLUMNS, QUERY_COLUMNS, query_columns
from aerorom.data.xfoil import MAX_FLAP_DEG

INPUT_NAMES = QUERY_COLUMNS
FLAP_INPUT_NAMES = FLAP_QUERY_COLUMNS
#: Queries beyond these are not airfoil operating points at all (e.g. camber given in percent), not just outside
#: a model's envelope, so they are rejected rather than flagged.
VALID_RANGE = {
    "alpha_deg": (-90.0, 90.0),
    "camber": (-0.2, 0.2),
    FLAP_COLUMN: (-MAX_FLAP_DEG, MAX_FLAP_DEG),
    "re": (1e3, 1e9),
}
#: Relative slack on the envelope's bounds, so a value written back from JSON (or a clipped one) still counts as in.
ENVELOPE_SLACK = 1e-9
#: What ``predict`` does with a query outside the envelope: ``raise`` (the default: an error naming the input, its
#: value and the envelope), ``clip`` (answer at the nearest envelope point, as :meth:`SectionModel.coefficients`),
#: ``nan`` (NaN for those queries, the others answered), ``extrapolate`` (the network's answer as it is: for a
#: protocol that measures extrapolation on purpose, e.g. the source study's unseen Re 1e6).
OUTSIDE_POLICIES = ("raise", "clip", "nan", "extrapolate")

Envelope = dict[str, tuple[float, float]]
#: ``predict``'s default for an input not given (None is a value, rejected with a TypeError as any non-number is).
UNSET: object = type("Unset", (), {"__repr__": lambda self: "<unset>"})()


@runtime_checkable
class SectionModel(Protocol):
    """What a controller and the evaluation need of a 2D section model."""

    envelope: Envelope

    def coefficients(self, alpha_deg, camber, re) -> tuple[np.ndarray, np.ndarray]:
        """Section (cl, cd); queries outside :attr:`envelope` are answered at the nearest envelope point."""
        ...

    def in_envelope(self, alpha_deg, camber, re) -> np.ndarray | bool:
        """True where the query lies inside :attr:`envelope`."""
        ...


class OutsideEnvelope(ValueError):
    """A query outside the model's envelope under the ``raise`` policy."""


def bad_input(name: str, value: object) -> ValueError:
    lo, hi = VALID_RANGE[name]
    hint = " (camber is a fraction of chord: 0.02 for 2%)" if name == "camber" else ""
    return ValueError(f"{name}={value!r} is not a valid query: must be finite and within [{lo:g}, {hi:g}]{hint}")


def input_names(envelope: Mapping[str, object]) -> tuple[str, str, str]:
    """The inputs of the model whose envelope this is: :data:`FLAP_INPUT_NAMES` if it bounds a flap angle."""
    return FLAP_INPUT_NAMES if FLAP_COLUMN in envelope else INPUT_NAMES


def check_scalar(alpha_deg: float, shape: float, re: float, names: tuple[str, ...] = INPUT_NAMES) -> None:
    """:func:`check_query`'s plausibility check on three floats, with plain comparisons (no array set-up); they are
    False for NaN, so NaN and infinities are rejected too."""
    for name, value in zip(names, (alpha_deg, shape, re)):
        lo, hi = VALID_RANGE[name]
        if not lo <= value <= hi:
            raise bad_input(name, value)


def as_real(name: str, value: object) -> np.ndarray:
    """``value`` as a float array if it is a real number (an int or a float, a NumPy one too) or an array (or list)
    of them; anything else (a bool, a complex number, a string or bytes, None, an object array) is a one-line
    TypeError naming ``name``: a number written as text or a flag is not silently turned into an angle."""
    if isinstance(value, (bool, np.bool_)):
        kind = "b"
    elif isinstance(value, (int, float, np.integer, np.floating)):
        return np.asarray(value, dtype=float)
    else:
        try:
            arr = np.asarray(value)
        except ValueError:  # a ragged list
            arr = np.empty(0, dtype=object)
        kind = arr.dtype.kind
        if kind in "iuf":
            return arr.astype(float, copy=False)
    what = {"b": "booleans", "c": "complex numbers", "U": "text", "S": "bytes"}.get(kind, type(value).__name__)
    raise TypeError(f"{name} must be a real number or an array of real numbers, got {what}: {value!r:.60}")


def check_query(
    alpha_deg, shape, re, plausible: bool = True, names: tuple[str, ...] = INPUT_NAMES
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The three inputs (named ``names``) as broadcast float arrays: the one check of every query path.

    A TypeError names an input that is not real numbers (:func:`as_real`); a ValueError the first non-finite value,
    and with ``plausible`` the first value outside :data:`VALID_RANGE`, or shapes that do not broadcast.
    """
    arrays = []
    for name, value in zip(names, (alpha_deg, shape, re)):
        arr = as_real(name, value)
        if plausible:
            lo, hi = VALID_RANGE[name]
            bad = ~((arr >= lo) & (arr <= hi))  # NaN compares False: rejected here too
        else:
            bad = ~np.isfinite(arr)
        if bad.any():
            raise bad_input(name, arr[bad].flat[0].item())
        arrays.append(arr)
    try:
        a, c, r = np.broadcast_arrays(*arrays)
    except ValueError:
        raise ValueError(f"{', '.join(names)} shapes {[a.shape for a in arrays]} do not broadcast") from None
    return a, c, r


def envelope_of(frame: pd.DataFrame) -> Envelope:
    """The (min, max) box of a table's queries (``tables.query_columns``): the envelope of a model fitted on it."""
    return {k: (float(frame[k].min()), float(frame[k].max())) for k in query_columns(frame)}


def as_envelope(raw: Mapping[str, object]) -> Envelope:
    """An envelope from JSON/config (lists) with its three keys checked."""
    if not isinstance(raw, Mapping):
        raise ValueError(f"envelope must be a mapping of {list(INPUT_NAMES)} to (min, max), got {type(raw).__name__}")
    names = input_names(raw)
    missing = [k for k in names if k not in raw]
    if missing:
        raise ValueError(f"envelope lacks {missing}; expected keys {list(names)}")
    out = {}
    for k in names:
        try:
            lo, hi = (float(v) for v in raw[k])  # type: ignore[attr-defined]
        except (TypeError, ValueError):
            lo, hi = math.nan, math.nan
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise ValueError(f"envelope {k} must be a finite (min, max) pair, got {raw[k]}")
        out[k] = (lo, hi)
    return out


def widened(envelope: Envelope) -> tuple[tuple[float, float], ...]:
    """The envelope's (lo, hi) per input in :func:`input_names` order, widened by :data:`ENVELOPE_SLACK`."""
    return tuple(
        (lo - ENVELOPE_SLACK * max(1.0, abs(lo)), hi + ENVELOPE_SLACK * max(1.0, abs(hi)))
        for lo, hi in (envelope[k] for k in input_names(envelope))
    )


def inside(envelope: Envelope, a: np.ndarray, c: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Boolean mask of the (already checked, broadcast) queries lying in ``envelope``."""
    ok = np.ones(np.shape(a), dtype=bool)
    for values, (lo, hi) in zip((a, c, r), widened(envelope)):
        ok &= (values >= lo) & (values <= hi)
    return ok


def clip(envelope: Envelope, a: np.ndarray, c: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The queries moved to the nearest point of ``envelope``."""
    shape = input_names(envelope)[1]
    return (np.clip(a, *envelope["alpha_deg"]), np.clip(c, *envelope[shape]), np.clip(r, *envelope["re"]))


def check_policy(outside: object) -> str:
    if outside not in OUTSIDE_POLICIES:
        raise ValueError(
            f"outside={outside!r} is not a policy for queries outside the envelope; choose from "
            f"{list(OUTSIDE_POLICIES)}"
        )
    return str(outside)


def outside_error(envelope: Envelope, a: np.ndarray, c: np.ndarray, r: np.ndarray, ok: np.ndarray) -> OutsideEnvelope:
    """The ``raise`` policy's error: how many queries are outside, the first one, which input and the envelope."""
    first = int(np.flatnonzero(~ok.ravel())[0])
    names = input_names(envelope)
    values = {k: float(v.ravel()[first]) for k, v in zip(names, (a, c, r))}
    beyond = [
        f"{k}={values[k]:g} outside [{envelope[k][0]:g}, {envelope[k][1]:g}]"
        for k, (lo, hi) in zip(names, widened(envelope))
        if not lo <= values[k] <= hi
    ]
    count = f"{ok.size - int(np.count_nonzero(ok))} of {ok.size} queries lie" if ok.size > 1 else "the query lies"
    return OutsideEnvelope(
        f"{count} outside the model's envelope (the training data's box); first: {', '.join(beyond)}. "
        f"A network's answer there is an extrapolation: pass outside='clip' (nearest envelope point), 'nan' or "
        f"'extrapolate' to predict(), or set the model's .outside, to choose deliberately"
    )


class EnvelopePolicy:
    """``predict`` / ``coefficients`` / ``in_envelope`` of a trained section model, with the envelope policy.

    Subclasses set :attr:`envelope` through :meth:`_set_envelope` (its keys fix :attr:`inputs`) and implement
    ``_predict_valid(a, s, r)`` (Python floats already checked plausible -> (cl, cd) floats) and
    ``_predict_checked(a, s, r)`` (checked, broadcast arrays -> (cl, cd) arrays of their shape), ``s`` the shape
    input. :attr:`outside` is the default policy of :meth:`predict`; :attr:`outside_count` counts the queries
    answered outside the envelope (clipped, NaN or extrapolated).
    """

    envelope: Envelope
    #: The model's inputs: :data:`INPUT_NAMES` (a NACA family, by camber) or :data:`FLAP_INPUT_NAMES`.
    inputs: tuple[str, str, str] = INPUT_NAMES
    outside_count: int = 0
    _outside: str = "raise"
    _bounds: tuple[tuple[float, float], ...]
    _valid_bounds: tuple[tuple[float, float], ...]

    @property
    def outside(self) -> str:
        """The default policy of :meth:`predict` for queries outside the envelope (checked when set)."""
        return self._outside

    @outside.setter
    def outside(self, policy: str) -> None:
        self._outside = check_policy(policy)

    def _set_envelope(self, envelope: Envelope) -> None:
        self.envelope = envelope
        self.inputs = input_names(envelope)
        self._bounds = widened(envelope)
        # the float fast path's box: the widened envelope within VALID_RANGE, so one set of comparisons makes both
        # checks (a query outside it goes to _scalar_outside, which tells an implausible input from an outside one)
        self._valid_bounds = tuple(
            (max(lo, VALID_RANGE[k][0]), min(hi, VALID_RANGE[k][1])) for k, (lo, hi) in zip(self.inputs, self._bounds)
        )
        self.outside_count = 0

    def _predict_valid(self, alpha_deg: float, shape: float, re: float) -> tuple[float, float]:
        raise NotImplementedError

    def _predict_checked(self, a: np.ndarray, s: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError

    def _shape(self, shape, camber, flap_deg):
        """The shape input, given positionally (``shape``) or by its own name; a TypeError names a keyword that is
        not one of this model's inputs, or a missing one."""
        given = {k: v for k, v in (("camber", camber), (FLAP_COLUMN, flap_deg)) if v is not UNSET}
        wrong = [k for k in given if k != self.inputs[1]]
        if wrong and self.inputs[1] == FLAP_COLUMN:
            raise TypeError(
                "this model is one flapped section, its camber is the section's own: query it with "
                "predict(alpha_deg=..., re=..., flap_deg=...)"
            )
        if wrong:
            raise TypeError("flap_deg is not an input of this model (a NACA family, by camber): give camber=")
        if (shape is UNSET) == (not given):
            what = "given twice (positionally and by name)" if given else "missing"
            raise TypeError(f"predict(): {self.inputs[1]} {what}")
        return shape if shape is not UNSET else given[self.inputs[1]]

    def predict(self, alpha_deg, shape=UNSET, re=UNSET, outside: str | None = None, *, camber=UNSET, flap_deg=UNSET):
        """Section lift and drag coefficients (CL, CD) of the model (an ensemble: its members' mean).

        ``predict(alpha_deg, camber, re)`` for a NACA family model, ``predict(alpha_deg=..., re=..., flap_deg=...)``
        for a flapped section (whose camber is its own); positionally, the second input is the model's shape
        (:attr:`inputs`).

        Parameters
        ----------
        alpha_deg : float or array_like of float
            Angle of attack [deg].
        shape : float or array_like of float, optional
            The second of :attr:`inputs`, positionally: camber or flap deflection.
        re : float or array_like of float
            Chord Reynolds number [-].
        outside : {"raise", "clip", "nan", "extrapolate"}, optional
            What to do with queries outside :attr:`envelope` (the training data's box); default :attr:`outside`
            (``"raise"``): see :data:`OUTSIDE_POLICIES`.
        camber : float or array_like of float, optional
            Maximum camber as a fraction of chord [-] (0.02 for 2 %): a NACA family model's shape.
        flap_deg : float or array_like of float, optional
            Flap deflection [deg], positive trailing edge down: a flapped section model's shape.

        Returns
        -------
        cl, cd : float or numpy.ndarray
            Python floats for three real numbers in, else float64 arrays of the inputs' broadcast shape [-].

        Raises
        ------
        TypeError
            An input is not a real number or an array of real numbers (a bool, a complex number, text), or a shape
            keyword is not this model's (``flap_deg`` to a NACA family model, ``camber`` to a flapped section).
        ValueError
            An input is non-finite or implausible (camber in percent, alpha beyond +-90 deg), shapes do not
            broadcast, or (:class:`OutsideEnvelope`) a query lies outside the envelope under ``outside="raise"``.
        """
        if camber is not UNSET or flap_deg is not UNSET or shape is UNSET:
            shape = self._shape(shape, camber, flap_deg)
        if re is UNSET:
            raise TypeError("predict(): re missing")
        if type(alpha_deg) is float and type(shape) is float and type(re) is float:
            (a0, a1), (c0, c1), (r0, r1) = self._valid_bounds  # inside the envelope and plausible
            if a0 <= alpha_deg <= a1 and c0 <= shape <= c1 and r0 <= re <= r1:  # False for NaN as well
                if outside is not None and outside not in OUTSIDE_POLICIES:
                    check_policy(outside)  # a misspelt policy is an error even where it is not needed
                return self._predict_valid(alpha_deg, shape, re)
            return self._scalar_outside(alpha_deg, shape, re, outside)
        a, c, r = check_query(alpha_deg, shape, re, names=self.inputs)
        ok = inside(self.envelope, a, c, r)
        n_out = ok.size - int(np.count_nonzero(ok))
        policy = self._outside if outside is None else check_policy(outside)
        if n_out:
            if policy == "raise":
                raise outside_error(self.envelope, a, c, r, ok)
            self.outside_count += n_out
            if policy == "clip":
                a, c, r = clip(self.envelope, a, c, r)
        cl, cd = self._predict_checked(a, c, r)
        if n_out and policy == "nan":
            cl, cd = np.where(ok, cl, np.nan), np.where(ok, cd, np.nan)
        if np.ndim(cl) == 0:
            return float(cl), float(cd)
        return cl, cd

    def predict_inside(self, a: np.ndarray, s: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(CL, CD) float arrays at queries a caller has already checked (:func:`check_query`) and moved inside
        :attr:`envelope` (:func:`clip`), as the simulation's aero adapter does: no second check and no count in
        :attr:`outside_count` (that caller counts its own)."""
        return self._predict_checked(a, s, r)

    def _scalar_outside(self, alpha_deg: float, shape: float, re: float, outside: str | None) -> tuple[float, float]:
        """A float query outside the fast path's box (implausible, or outside the envelope), without the array
        path's set-up cost."""
        check_scalar(alpha_deg, shape, re, self.inputs)
        values = (alpha_deg, shape, re)
        policy = self._outside if outside is None else check_policy(outside)
        if policy == "raise":
            a, c, r = (np.array(v) for v in values)
            raise outside_error(self.envelope, a, c, r, np.array(False))
        self.outside_count += 1
        if policy == "nan":
            return math.nan, math.nan
        if policy == "clip":
            (a0, a1), (c0, c1), (r0, r1) = (self.envelope[k] for k in self.inputs)
            alpha_deg, shape, re = min(max(alpha_deg, a0), a1), min(max(shape, c0), c1), min(max(re, r0), r1)
            check_scalar(alpha_deg, shape, re, self.inputs)  # an envelope read from a file may reach beyond VALID_RANGE
        return self._predict_valid(alpha_deg, shape, re)

    def coefficients(self, alpha_deg, shape, re):
        """(CL, CD) with queries outside the envelope answered at its nearest point (the :class:`SectionModel`
        contract, as the simulation's aero models do); they are counted in :attr:`outside_count`."""
        return self.predict(alpha_deg, shape, re, outside="clip")

    def in_envelope(self, alpha_deg, shape, re):
        """True where the query lies inside the training data's (alpha, shape, Re) box."""
        if type(alpha_deg) is float and type(shape) is float and type(re) is float:
            if not (math.isfinite(alpha_deg) and math.isfinite(shape) and math.isfinite(re)):
                raise ValueError(f"non-finite query alpha_deg={alpha_deg}, {self.inputs[1]}={shape}, re={re}")
            (a0, a1), (c0, c1), (r0, r1) = self._bounds
            return a0 <= alpha_deg <= a1 and c0 <= shape <= c1 and r0 <= re <= r1
        ok = inside(self.envelope, *check_query(alpha_deg, shape, re, names=self.inputs))
        return bool(ok) if ok.shape == () else ok
