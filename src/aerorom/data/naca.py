"""NACA 4-digit sections: labels <-> (camber, camber position, thickness), and XFOIL-identical coordinates.

Labels are the usual codes (``NACA2412``) and, for a camber that is not a whole percent, the camber in percent
written out in front of the position and thickness digits (``NACA1.5412`` = 1.5 % camber at 40 % chord, 12 %
thick). Integer cambers always keep their usual 4-digit label, so ``section_label(0.02, 0.4, 0.12)`` is
``NACA2412`` whatever produced it.

XFOIL's ``NACA`` command takes only integer digits; :func:`naca4_coordinates` reproduces the buffer airfoil it
builds (XFOIL 6.99 ``naca.f``/``xfoil.f``), so ``LOAD`` of these coordinates followed by ``PANE`` gives exactly the
polar of the built-in command for integer codes, and the same construction for fractional ones.
"""

from __future__ import annotations

import math
import re as _re

import numpy as np

# NACA1.5412 -> ("1.5", "4", "12"); the camber digit may carry decimals, position and thickness may not
_SECTION = _re.compile(r"^\s*NACA\s*(\d(?:\.\d+)?)(\d)(\d\d)\s*$", _re.IGNORECASE)
_CAMBER_DECIMALS = 4  # camber in percent is written with at most this many decimals (0.0001 % of chord)

#: XFOIL's NACA4 buffer: points per side (IQX/3 in XFOIL 6.99) and the x-spacing exponent.
NSIDE = 123
_SPACING_EXPONENT = 1.5
_TE_COEFFICIENT = -0.1015  # the original open-trailing-edge NACA thickness polynomial, as in XFOIL


def naca4_params(code: str) -> tuple[float, float, float]:
    """``"NACA2412"`` -> (camber 0.02, camber position 0.4, thickness 0.12), all fractions of chord.

    Fractional-camber labels are accepted too: ``"NACA1.5412"`` -> (0.015, 0.4, 0.12).
    """
    match = _SECTION.match(code)
    if not match:
        raise ValueError(f"not a NACA 4-digit code: {code!r} (expected e.g. 'NACA2412' or 'NACA1.5412')")
    m = float(match.group(1))
    p, t = int(match.group(2)), int(match.group(3))
    if t == 0:
        raise ValueError(f"NACA code {code!r} has zero thickness")
    if (m == 0) != (p == 0):
        raise ValueError(f"NACA code {code!r}: camber and camber position must be both zero or both non-zero")
    return round(m / 100.0, _CAMBER_DECIMALS + 2), p / 10.0, t / 100.0


def naca4_code(camber: float, camber_pos: float, thickness: float) -> str:
    """(0.02, 0.4, 0.12) -> ``"NACA2412"``; values must sit on the code's digit grid (1 % / 10 % / 1 %)."""
    _check_level("camber", camber, 100, 9)
    return section_label(camber, camber_pos, thickness)


def section_label(camber: float, camber_pos: float, thickness: float) -> str:
    """(0.015, 0.4, 0.12) -> ``"NACA1.5412"``; whole-percent cambers give the usual code (``NACA2412``).

    Camber may be any value in [0, 0.1) with at most four decimals in percent; position and thickness must sit on
    the code's digit grid (10 % / 1 %).
    """
    pct = camber * 100 if math.isfinite(camber) else -1.0
    if not (0 <= pct < 10 and abs(pct - round(pct, _CAMBER_DECIMALS)) < 1e-6):
        raise ValueError(
            f"camber={camber!r} cannot be written as a NACA 4-digit label "
            f"(needs a value in [0, 0.1) with at most {_CAMBER_DECIMALS} decimals in percent)"
        )
    p = _check_level("camber_pos", camber_pos, 10, 9)
    t = _check_level("thickness", thickness, 100, 99)
    pct = round(pct, _CAMBER_DECIMALS)
    if pct == 0:
        p = 0  # symmetric section: the position digit is meaningless, XFOIL's convention is 00xx
    elif p == 0:
        raise ValueError(f"camber={camber} needs a non-zero camber_pos")
    if t == 0:
        raise ValueError("thickness must be > 0")
    m = str(int(pct)) if pct == int(pct) else f"{pct:.{_CAMBER_DECIMALS}f}".rstrip("0")
    return f"NACA{m}{p}{t:02d}"


def _check_level(name: str, value: float, scale: int, top: int) -> int:
    level = round(value * scale) if math.isfinite(value) else -1
    if not (level >= 0 and abs(value * scale - level) < 1e-6 and level <= top):
        raise ValueError(
            f"{name}={value!r} cannot be written as a NACA 4-digit code "
            f"(needs a multiple of {1 / scale:g} in [0, {top / scale:g}])"
        )
    return int(level)


def naca4_coordinates(camber: float, camber_pos: float, thickness: float, nside: int = NSIDE) -> np.ndarray:
    """XFOIL's NACA 4-digit buffer airfoil: ``(2 nside - 1, 2)`` points, TE -> upper -> LE -> lower -> TE.

    As XFOIL builds it: x = 1 - 2.5 f (1-f)^1.5 - (1-f)^2.5 with f = i/(nside-1) (points bunched at LE and TE),
    the open-trailing-edge thickness polynomial (x^4 coefficient -0.1015), and the half-thickness added
    *vertically* to the camber line (y = yc +- yt, not normal to it).
    """
    f = np.arange(nside) / (nside - 1)
    an = _SPACING_EXPONENT
    x = 1.0 - (an + 1) * f * (1 - f) ** an - (1 - f) ** (an + 1)
    x[-1] = 1.0
    poly = 0.29690 * np.sqrt(x) - 0.12600 * x - 0.35160 * x**2 + 0.28430 * x**3 + _TE_COEFFICIENT * x**4
    yt = poly * thickness / 0.20
    if camber > 0:
        m, p = camber, camber_pos
        yc = np.where(x < p, m / p**2 * (2 * p * x - x**2), m / (1 - p) ** 2 * ((1 - 2 * p) + 2 * p * x - x**2))
    else:
        yc = np.zeros_like(x)
    xs = np.concatenate([x[::-1], x[1:]])
    ys = np.concatenate([(yc + yt)[::-1], (yc - yt)[1:]])
    return np.column_stack([xs, ys])


def coordinates_for(label: str) -> np.ndarray:
    """XFOIL-identical coordinates of a section label (see :func:`naca4_coordinates`)."""
    return naca4_coordinates(*naca4_params(label))
