"""NACA 4-digit codes: parse a code into (camber, camber position, thickness) and write one back."""

from __future__ import annotations

import math
import re as _re

_NACA4 = _re.compile(r"^\s*NACA\s*(\d)(\d)(\d\d)\s*$", _re.IGNORECASE)


def naca4_params(code: str) -> tuple[float, float, float]:
    """``"NACA2412"`` -> (camber 0.02, camber position 0.4, thickness 0.12), all fractions of chord."""
    match = _NACA4.match(code)
    if not match:
        raise ValueError(f"not a NACA 4-digit code: {code!r} (expected e.g. 'NACA2412')")
    m, p, t = (int(g) for g in match.groups())
    if t == 0:
        raise ValueError(f"NACA code {code!r} has zero thickness")
    if (m == 0) != (p == 0):
        raise ValueError(f"NACA code {code!r}: camber and camber position must be both zero or both non-zero")
    return m / 100.0, p / 10.0, t / 100.0


def naca4_code(camber: float, camber_pos: float, thickness: float) -> str:
    """(0.02, 0.4, 0.12) -> ``"NACA2412"``; values must sit on the code's digit grid (1 % / 10 % / 1 %)."""
    digits = []
    for name, value, scale, top in (
        ("camber", camber, 100, 9),
        ("camber_pos", camber_pos, 10, 9),
        ("thickness", thickness, 100, 99),
    ):
        level = round(value * scale) if math.isfinite(value) else -1
        if not (level >= 0 and abs(value * scale - level) < 1e-6 and level <= top):
            raise ValueError(
                f"{name}={value!r} cannot be written as a NACA 4-digit code "
                f"(needs a multiple of {1 / scale:g} in [0, {top / scale:g}])"
            )
        digits.append(level)
    m, p, t = digits
    if m == 0:
        p = 0  # symmetric section: the position digit is meaningless, XFOIL's convention is 00xx
    elif p == 0:
        raise ValueError(f"camber={camber} needs a non-zero camber_pos")
    if t == 0:
        raise ValueError("thickness must be > 0")
    return f"NACA{m}{p}{t:02d}"
