"""Parse XFOIL polar files (``PACC`` output) strictly: anything malformed names the file and line.

A polar file is a header (version, airfoil name, Mach/Re/Ncrit line, column names, a dashed rule) followed by
one row per converged angle. XFOIL 6.99 adds ``Top_Itr``/``Bot_Itr`` columns; older versions do not. Fields
XFOIL could not fit in its format (``********``) become NaN, which the cleaning step then drops and reports.
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

import pandas as pd

#: Columns every XFOIL polar has, in file order; returned by :func:`parse_polar`.
POLAR_COLUMNS = ("alpha", "CL", "CD", "CDp", "CM", "Top_Xtr", "Bot_Xtr")

_NAME = re.compile(r"Calculated polar for:\s*(.*?)\s*$")
_VERSION = re.compile(r"XFOIL\s+Version\s+([\d.]+)")
_NUMBER = r"([-+]?\d*\.?\d+(?:[eE][-+]?\d+)?)"
_MACH = re.compile(r"Mach\s*=\s*" + _NUMBER)
_RE_KEY = re.compile(r"\bRe\s*=")
_RE = re.compile(r"Re\s*=\s*" + _NUMBER + r"\s*e\s*([-+]?\d+)")
_NCRIT = re.compile(r"Ncrit\s*=\s*" + _NUMBER + r"(?:\s+" + _NUMBER + r")?")
_XTRF = re.compile(r"xtrf\s*=\s*" + _NUMBER + r"\s*\(top\)\s*" + _NUMBER)


class PolarFormatError(ValueError):
    """A polar file is malformed or truncated; the message names the file and the line."""

    def __init__(self, path: str | os.PathLike, line: int | None, problem: str):
        self.path, self.line, self.problem = Path(path), line, problem
        where = f"{path}, line {line}" if line is not None else f"{path}"
        super().__init__(f"{where}: {problem}")


def parse_polar(path: str | os.PathLike) -> pd.DataFrame:
    """Read one XFOIL polar file into a DataFrame with :data:`POLAR_COLUMNS` (one row per converged angle).

    Header metadata goes into ``frame.attrs``: ``airfoil`` (as XFOIL names it, e.g. "NACA 2412"), ``re``,
    ``mach``, ``ncrit`` (top; ``ncrit_bot`` too), ``xtrf_top``, ``xtrf_bot``, ``xfoil_version``, ``source``.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except UnicodeDecodeError as exc:
        raise PolarFormatError(path, None, f"not a text file ({exc.reason})") from None
    lines = text.splitlines()
    if not lines or not text.strip():
        raise PolarFormatError(path, 1 if lines else None, "file is empty")

    meta: dict[str, object] = {"source": str(path)}
    header_line = None  # 0-based index of the column-name line
    for i, line in enumerate(lines):
        if m := _VERSION.search(line):
            meta["xfoil_version"] = m.group(1)
        if m := _NAME.search(line):
            meta["airfoil"] = m.group(1)
        if m := _XTRF.search(line):
            meta["xtrf_top"], meta["xtrf_bot"] = float(m.group(1)), float(m.group(2))
        if _RE_KEY.search(line):
            m_re, m_mach, m_ncrit = _RE.search(line), _MACH.search(line), _NCRIT.search(line)
            if not (m_re and m_mach and m_ncrit):
                raise PolarFormatError(path, i + 1, f"cannot read Mach/Re/Ncrit from {line.strip()!r}")
            meta["re"] = float(m_re.group(1)) * 10.0 ** int(m_re.group(2))
            meta["mach"] = float(m_mach.group(1))
            meta["ncrit"] = float(m_ncrit.group(1))
            meta["ncrit_bot"] = float(m_ncrit.group(2) or m_ncrit.group(1))
        if line.split()[:1] == ["alpha"]:
            header_line = i
            break

    if "airfoil" not in meta:
        raise PolarFormatError(path, 1, "not an XFOIL polar file: no 'Calculated polar for:' line")
    if "re" not in meta:
        raise PolarFormatError(path, len(lines), "header has no 'Mach = ... Re = ... Ncrit = ...' line (truncated?)")
    if header_line is None:
        raise PolarFormatError(path, len(lines), "file ends before the column header 'alpha CL CD ...' (truncated?)")

    columns = lines[header_line].split()
    if tuple(columns[: len(POLAR_COLUMNS)]) != POLAR_COLUMNS:
        raise PolarFormatError(
            path, header_line + 1, f"unexpected columns {columns}; expected them to start with {list(POLAR_COLUMNS)}"
        )
    rule = header_line + 1
    if rule >= len(lines) or not set(lines[rule].replace(" ", "")) <= {"-"} or not lines[rule].strip():
        raise PolarFormatError(path, rule + 1, "expected the dashed rule below the column header")

    rows = []
    for i in range(rule + 1, len(lines)):
        fields = lines[i].split()
        if not fields:
            continue
        if len(fields) != len(columns):
            raise PolarFormatError(
                path,
                i + 1,
                f"expected {len(columns)} values, found {len(fields)} "
                f"(truncated or corrupted row: {lines[i].strip()!r})",
            )
        rows.append([_value(path, i + 1, name, f) for name, f in zip(columns, fields)][: len(POLAR_COLUMNS)])

    frame = pd.DataFrame(rows, columns=list(POLAR_COLUMNS), dtype=float)
    frame.attrs.update(meta)
    return frame


def _value(path: Path, line: int, column: str, field: str) -> float:
    if set(field) == {"*"}:  # XFOIL's Fortran format overflowed: the value exists but is unknown
        return math.nan
    try:
        return float(field)
    except ValueError:
        raise PolarFormatError(path, line, f"column {column!r}: {field!r} is not a number") from None
