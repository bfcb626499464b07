"""Queries of a section model: the one input check of ``(alpha_deg, camber, re)`` and the one envelope.

A *section model* answers 2D lift and drag coefficients for an angle of attack [deg], a camber [fraction of chord]
and a Reynolds number [-]. The PI-ROM and the simulation's aero adapters (XFOIL table, physics baseline) all
satisfy :class:`SectionModel`, so a controller can decide with any of them.

The *envelope* is the box of the data a model was fitted on: ``{"alpha_deg": (lo, hi), "camber": (lo, hi),
"re": (lo, hi)}``. Outside it a model extrapolates; callers are told (``in_envelope``) and count it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, Protocol, runtime_checkable

import numpy as np
import pandas as pd

from aerorom.data.tables import QUERY_COLUMNS

INPUT_NAMES = QUERY_COLUMNS
#: Queries beyond these are not airfoil operating points at all (e.g. camber given in percent), not just outside
#: a model's envelope, so they are rejected rather than flagged.
VALID_RANGE = {"alpha_deg": (-90.0, 90.0), "camber": (-0.2, 0.2), "re": (1e3, 1e9)}
#: Relative slack on the envelope's bounds, so a value written back from JSON (or a clipped one) still counts as in.
ENVELOPE_SLACK = 1e-9

Envelope = dict[str, tuple[float, float]]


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


@runtime_checkable
class Predictor(SectionModel, Protocol):
    """A section model that also answers raw (unclipped) predictions: the PI-ROM and its seed ensemble."""

    def predict(self, alpha_deg, camber, re) -> tuple[Any, Any]:
        """(cl, cd) at the queries as given (floats in, floats out; arrays broadcast)."""
        ...


def bad_input(name: str, value: object) -> ValueError:
    lo, hi = VALID_RANGE[name]
    hint = " (camber is a fraction of chord: 0.02 for 2%)" if name == "camber" else ""
    return ValueError(f"{name}={value!r} is not a valid query: must be finite and within [{lo:g}, {hi:g}]{hint}")


def check_query(alpha_deg, camber, re, plausible: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The three inputs as broadcast float arrays; a ValueError names the first bad one.

    Non-finite values are always rejected; with ``plausible`` values outside :data:`VALID_RANGE` too.
    """
    arrays = []
    for name, value in zip(INPUT_NAMES, (alpha_deg, camber, re)):
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be numeric, got {type(value).__name__}") from None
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
        raise ValueError(f"alpha_deg, camber, re shapes {[a.shape for a in arrays]} do not broadcast") from None
    return a, c, r


def envelope_of(frame: pd.DataFrame) -> Envelope:
    """The (min, max) box of a table's queries: the envelope of a model fitted on it."""
    return {k: (float(frame[k].min()), float(frame[k].max())) for k in INPUT_NAMES}


def as_envelope(raw: Mapping[str, object]) -> Envelope:
    """An envelope from JSON/config (lists) with its three keys checked."""
    missing = [k for k in INPUT_NAMES if k not in raw]
    if missing:
        raise ValueError(f"envelope lacks {missing}; expected keys {list(INPUT_NAMES)}")
    out = {}
    for k in INPUT_NAMES:
        lo, hi = (float(v) for v in raw[k])  # type: ignore[attr-defined]
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise ValueError(f"envelope {k} must be a finite (min, max) pair, got {raw[k]}")
        out[k] = (lo, hi)
    return out


def inside(envelope: Envelope, a: np.ndarray, c: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Boolean mask of the (already checked, broadcast) queries lying in ``envelope``."""
    ok = np.ones(np.shape(a), dtype=bool)
    for values, key in ((a, "alpha_deg"), (c, "camber"), (r, "re")):
        lo, hi = envelope[key]
        ok &= (values >= lo - ENVELOPE_SLACK * max(1.0, abs(lo))) & (values <= hi + ENVELOPE_SLACK * max(1.0, abs(hi)))
    return ok


def clip(envelope: Envelope, a: np.ndarray, c: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The queries moved to the nearest point of ``envelope``."""
    return (np.clip(a, *envelope["alpha_deg"]), np.clip(c, *envelope["camber"]), np.clip(r, *envelope["re"]))
