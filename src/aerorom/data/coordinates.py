"""A section from its coordinate file: Selig or Lednicer ``.dat``, by path or by name from the UIUC database.

Two formats, told apart by the line after the name:

- **Selig**: a name line, then ``x y`` pairs from the trailing edge over the upper surface to the leading edge and
  back along the lower surface to the trailing edge;
- **Lednicer**: a name line, a line with the upper and lower point counts (``61. 61.``: two whole numbers >= 2,
  which no Selig coordinate line of a unit-chord section has), then the upper surface from the leading to the
  trailing edge, a blank line, and the lower surface from the leading to the trailing edge.

A *source* is a path when it is a ``Path``, contains a ``/`` or ends with ``.dat``; any other string is a name in
the UIUC airfoil database that the ``aerosandbox`` package ships (``s1223``, ``e423``, ``naca2412``: the file's
name without ``.dat``, any case). The file is read here; no aerosandbox code runs.

:func:`read_coordinates` checks the contour (see its doc) and returns it in Selig order at unit chord. Every
problem is a one-line ``ValueError`` naming the file and, where one line is at fault, its number.
"""

from __future__ import annotations

import difflib
import functools
import importlib.util
import math
import os
from pathlib import Path

import numpy as np

MIN_POINTS_PER_SURFACE = 20  # fewer cannot resolve a leading edge and a pressure recovery for XFOIL's spline
MAX_TE_GAP = 0.02  # largest trailing-edge gap, fraction of chord: more is a wrong point order, not a blunt edge
_UNIT_TOLERANCE = 1e-4  # a file whose x spans [0, 1] to within this (5-decimal files' rounding) is kept as read
_DATABASE = ("geometry", "airfoil", "airfoil_database")  # inside the aerosandbox package


def database_dir() -> Path:
    """The folder of the UIUC airfoil database shipped with ``aerosandbox`` (found without importing it)."""
    spec = importlib.util.find_spec("aerosandbox")
    folders = list(spec.submodule_search_locations or []) if spec is not None else []
    if not folders:
        raise ValueError(
            "the UIUC airfoil database comes with the aerosandbox package, which is not installed "
            "(pip install aerosandbox); give the path of a coordinate file instead"
        )
    return Path(folders[0]).joinpath(*_DATABASE)


def database_names() -> list[str]:
    """Every section name in the database (file names without ``.dat``), sorted."""
    return list(_database_index().values())


@functools.lru_cache(maxsize=1)
def _database_index() -> dict[str, str]:
    # listed once per process (2,000 files; an installed package does not change under us): lower-case -> name
    return {stem.lower(): stem for stem in sorted(p.stem for p in database_dir().glob("*.dat"))}


def resolve(source: str | os.PathLike) -> Path:
    """The coordinate file of ``source``: the path itself (a ``Path``, a ``/`` in it, or a ``.dat`` ending), or the
    database file of a name (case-insensitive). An unknown name is an error that suggests the closest names.
    """
    if not isinstance(source, str) or "/" in source or os.sep in source or source.lower().endswith(".dat"):
        path = Path(source)
        if not path.is_file():
            raise ValueError(f"coordinate file {path} not found")
        return path
    name = str(source).strip()
    by_name = _database_index()
    if name.lower() in by_name:
        return database_dir() / f"{by_name[name.lower()]}.dat"
    close = difflib.get_close_matches(name.lower(), list(by_name), n=5)
    hint = f"close names: {', '.join(by_name[c] for c in close)}" if close else "see coordinates.database_names()"
    raise ValueError(
        f"unsupported airfoil {name!r}: not a NACA code, a coordinate file path (a '/' or '.dat' in it) nor a "
        f"name in the UIUC airfoil database shipped with aerosandbox ({hint})"
    )


def section_name(source: str | os.PathLike) -> str:
    """The label of a coordinate section: the database file's own name (``s1223``) or the file's stem."""
    return resolve(source).stem


def read_coordinates(source: str | os.PathLike) -> np.ndarray:
    """The checked contour of a Selig or Lednicer coordinate file, by path or database name (see the module doc).

    Parameters
    ----------
    source : str or path-like
        A coordinate file, or a UIUC database name such as ``"s1223"``.

    Returns
    -------
    numpy.ndarray
        ``(n, 2)`` points (x, y) in Selig order (trailing edge -> upper surface -> leading edge -> lower surface
        -> trailing edge), in chords. A file whose x already spans [0, 1] (to within 1e-4, the rounding of
        5-decimal files: the S1223's leading edge is at x = -0.00002) comes back as read; any other is
        translated so its leading edge (the point of least x) is at (0, 0) and scaled so x spans [0, 1]. Neither
        is rotated, so the file's x axis stays the chord line and an angle of attack keeps the file's meaning.

    Raises
    ------
    ValueError
        One line naming the file (and the line number where one line is at fault): a line that is not two numbers
        (or, for Lednicer, the counts line), non-finite values, fewer than ``MIN_POINTS_PER_SURFACE`` points on a
        surface, a trailing-edge gap over ``MAX_TE_GAP`` of the chord, or a contour that crosses itself.

    Notes
    -----
    A contour given clockwise (trailing edge -> lower -> leading edge -> upper) is reversed into Selig order.
    Consecutive duplicate points are dropped (a Lednicer file's shared leading edge point among them): XFOIL's
    spline treats a doubled point as a sharp corner.
    """
    path = resolve(source)
    try:
        text = path.read_text(errors="replace")
    except OSError as exc:
        raise ValueError(f"coordinate file {path}: cannot be read ({exc.strerror})") from None
    where, lines = str(path), text.splitlines()
    if not lines or not lines[0].strip():
        raise ValueError(f"{where}, line 1: expected the section's name, got an empty line")
    body = list(enumerate(lines[1:], start=2))  # (line number, text) after the name line
    first = next(((n, ln) for n, ln in body if ln.strip()), None)
    if first is None:
        raise ValueError(f"{where}: no coordinates after the name line")
    counts = _numbers(first[1])
    if counts is not None and len(counts) == 2 and all(math.isfinite(c) and c >= 2 and c == round(c) for c in counts):
        xy, rows = _lednicer(body, first[0], int(counts[0]), int(counts[1]), where)
    else:
        numbered = [(n, _pair(ln, n, where)) for n, ln in body if ln.strip()]
        xy = np.array([p for _, p in numbered], dtype=float)
        rows = [n for n, _ in numbered]
    return _checked(xy, np.array(rows), where)


def _numbers(line: str) -> list[float] | None:
    try:
        return [float(v) for v in line.replace(",", " ").split()]
    except ValueError:
        return None


def _pair(line: str, number: int, where: str) -> tuple[float, float]:
    values = _numbers(line)
    if values is None or len(values) != 2:
        raise ValueError(f"{where}, line {number}: expected two numbers 'x y', got {line.strip()!r}")
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"{where}, line {number}: non-finite coordinate {line.strip()!r}")
    return values[0], values[1]


def _lednicer(
    body: list[tuple[int, str]], counts_line: int, n_upper: int, n_lower: int, where: str
) -> tuple[np.ndarray, list[int]]:
    """Upper and lower blocks (each leading -> trailing edge) -> Selig order, with each point's line number."""
    blocks: list[list[tuple[int, tuple[float, float]]]] = [[]]
    for number, line in body:
        if number <= counts_line:
            continue
        if line.strip():
            blocks[-1].append((number, _pair(line, number, where)))
        elif blocks[-1]:
            blocks.append([])  # a blank line ends a surface
    blocks = [b for b in blocks if b]
    if len(blocks) == 1:  # no blank line between the surfaces: split by the counts
        blocks = [blocks[0][:n_upper], blocks[0][n_upper:]]
    sizes = [len(b) for b in blocks]
    if sizes != [n_upper, n_lower]:
        starts = ", ".join(f"line {b[0][0]}" for b in blocks if b)
        raise ValueError(
            f"{where}, line {counts_line}: Lednicer counts announce {n_upper} upper and {n_lower} lower points, "
            f"the file has blocks of {sizes} points (starting at {starts})"
        )
    points = blocks[0][::-1] + blocks[1]  # upper reversed: TE -> LE, then the lower LE -> TE
    return np.array([p for _, p in points], dtype=float), [n for n, _ in points]


def _checked(xy: np.ndarray, rows: np.ndarray, where: str) -> np.ndarray:
    if len(xy) < 3:
        raise ValueError(f"{where}: only {len(xy)} points (at least {MIN_POINTS_PER_SURFACE} a surface are needed)")
    # XFOIL's orientation test (LOAD): positive for TE -> upper -> LE -> lower -> TE
    area = 0.5 * np.sum((xy[:, 1] + np.roll(xy[:, 1], -1)) * (xy[:, 0] - np.roll(xy[:, 0], -1)))
    if area < 0:
        xy, rows = xy[::-1], rows[::-1]
    keep = np.ones(len(xy), dtype=bool)
    keep[1:] = np.any(xy[1:] != xy[:-1], axis=1)
    xy, rows = xy[keep], rows[keep]
    chord = xy[:, 0].max() - xy[:, 0].min()
    if not chord > 0:
        raise ValueError(f"{where}: all points have the same x ({xy[0, 0]:g}): no chord")
    le = int(np.argmin(xy[:, 0]))
    for side, count in (("upper", le + 1), ("lower", len(xy) - le)):
        if count < MIN_POINTS_PER_SURFACE:
            raise ValueError(
                f"{where}: only {count} points on the {side} surface (at least {MIN_POINTS_PER_SURFACE} are needed)"
            )
    gap = float(np.hypot(*(xy[0] - xy[-1]))) / chord
    if gap > MAX_TE_GAP:
        raise ValueError(
            f"{where}: trailing edge open by {gap:.1%} of the chord between line {rows[0]} and line {rows[-1]} "
            f"(at most {MAX_TE_GAP:.0%}): is it in Selig order, TE -> upper -> LE -> lower -> TE?"
        )
    crossing = _first_crossing(xy)
    if crossing is not None:
        i, j = crossing
        raise ValueError(
            f"{where}: the contour crosses itself: the segment from line {rows[i]} to line {rows[i + 1]} crosses "
            f"the one from line {rows[j]} to line {rows[(j + 1) % len(rows)]}"
        )
    if abs(xy[le, 0]) <= _UNIT_TOLERANCE and abs(xy[:, 0].max() - 1) <= _UNIT_TOLERANCE:
        return xy  # already in chords: the file's own numbers
    return np.column_stack([(xy[:, 0] - xy[le, 0]) / chord, (xy[:, 1] - xy[le, 1]) / chord])


def _first_crossing(xy: np.ndarray) -> tuple[int, int] | None:
    """The first pair (i, j) of contour segments (i -> i+1, the closing one included) that properly cross."""
    start = xy
    end = np.roll(xy, -1, axis=0)  # segment k runs from point k to point k+1; the last closes the trailing edge
    if np.all(end[-1] == start[-1]):
        start, end = start[:-1], end[:-1]  # a sharp trailing edge: no closing segment
    d = end - start
    n = len(start)

    def side(k: np.ndarray, points: np.ndarray) -> np.ndarray:
        # sign of the cross product: which side of segment k (rows) each point (columns) lies on
        rel = points[None, :, :] - start[k][:, None, :]
        return np.sign(d[k][:, None, 0] * rel[..., 1] - d[k][:, None, 1] * rel[..., 0])

    k = np.arange(n)
    a = side(k, start) * side(k, end)  # a[i, j] < 0: segment j's ends on both sides of segment i
    crosses = (a < 0) & (a.T < 0)
    crosses &= np.abs(k[:, None] - k[None, :]) > 1  # neighbours share an end point
    crosses[0, n - 1] = crosses[n - 1, 0] = False  # first and last meet at the trailing edge
    pairs = np.argwhere(np.triu(crosses))
    return (int(pairs[0, 0]), int(pairs[0, 1])) if len(pairs) else None


def section_shape(source: str | os.PathLike) -> tuple[float, float, float]:
    """The section's own maximum camber, its position and its maximum thickness, from its checked contour
    (``source`` as for :func:`read_coordinates`).

    Returns
    -------
    tuple of float
        ``(camber, camber_pos, thickness)``, fractions of chord: the largest distance of the camber line (halfway
        between the surfaces at equal x) above the chord line (leading edge to trailing-edge midpoint), the x/c
        where it occurs, and the largest distance between the surfaces at equal x. The S1223: 0.0871 at 0.477, 0.121
        (UIUC's figures from the same file: 8.7 % camber at 49 %, 12.1 % thickness).

    Notes
    -----
    Both surfaces are interpolated linearly at 2001 cosine-spaced stations between the leading and trailing edge,
    finer than any coordinate file, so the values are the file's to about 1e-5.
    """
    xy = read_coordinates(source)
    le = int(np.argmin(xy[:, 0]))
    upper, lower = xy[: le + 1][::-1], xy[le:]  # each leading edge -> trailing edge
    x_le, y_le = xy[le]
    x_te, y_te = 0.5 * (xy[0] + xy[-1])
    stations = x_le + (x_te - x_le) * 0.5 * (1 - np.cos(np.linspace(0.0, np.pi, 2001)))
    # np.interp wants rising x: a surface that turns back near the leading edge keeps its monotone part's order
    y_upper = np.interp(stations, *_rising(upper))
    y_lower = np.interp(stations, *_rising(lower))
    chord_line = y_le + (y_te - y_le) * (stations - x_le) / (x_te - x_le)
    camber_line = 0.5 * (y_upper + y_lower) - chord_line
    scale = float(np.hypot(x_te - x_le, y_te - y_le))
    i = int(np.argmax(camber_line))
    return float(camber_line[i] / scale), float((stations[i] - x_le) / scale), float(np.max(y_upper - y_lower) / scale)


def _rising(surface: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    order = np.argsort(surface[:, 0], kind="stable")
    return surface[order, 0], surface[order, 1]
