"""Tracks as curvature over distance: kappa(s) from a function, a circle, or a CSV of x, y points.

The lap simulation only needs kappa(s) (and the heading, for wind). Real circuits come as x, y samples every ~5 m;
a raw finite difference of those is noise, so the loop is fitted with a periodic smoothing spline and kappa is the
spline's analytic curvature, resampled on a uniform 1 m grid.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import interpolate

from aerorom.config import require

GRID_STEP_M = 1.0
MIN_POINTS = 20
SPRINT_LENGTH_M = 600.0
# geometry checks of x, y files (before any spline or grid is built, so a broken file cannot exhaust memory)
MAX_COORDINATE_M = 1e6  # |x|, |y| beyond 1000 km: not a circuit in metres (a unit or export error)
MAX_LENGTH_M = 100e3  # the longest loop accepted (the Nordschleife is 21 km); the 1 m grid scales with it
MIN_LENGTH_M = 20.0  # shorter than a skidpad circle: a unit error (mm or km given as m), not a circuit
MAX_STEP_FACTOR = 4.0  # a step this many times the median spacing is a wild point or a missing stretch
CLOSURE_FACTOR = 3.0  # last-to-first gap allowed, in median spacings
TURN_TOLERANCE = 0.05  # |turns - nearest whole number| accepted (the spline's curvature integrates to whole turns)
MIN_RADIUS_M = 3.0  # tighter than any hairpin's centre line: a curvature spike from noise or a kink
# a circle (track=circle) is a loop like any other: at least MIN_RADIUS_M (a car turns no tighter) and at most a
# loop of MAX_LENGTH_M (so a lap's trace stays a few MB: a 1e6 m radius would be 6283 km and ~0.5 GB of trace)
MAX_CIRCLE_RADIUS_M = MAX_LENGTH_M / (2 * math.pi)
WIDTH_COLUMNS = ("w_tr_right_m", "w_tr_left_m")  # a centre-line file's track widths [m] right and left of the line
SMOOTHING_TRIES_M = (0.3, 1.0, 3.0)  # smoothing values tried before a larger one is suggested for a noisy line


class TrackError(ValueError):
    """A track file or track definition is unusable; the message names the file, line or value."""


@dataclass
class TrackConfig:
    """Schema of the `track` config group."""

    kind: str = "sprint"  # sprint | circle | csv | circuit
    name: str = "sprint"
    radius_m: float = 100.0  # circle
    laps_closed: bool = True  # circle: closed loop (flying lap)
    path: str | None = None  # csv: any file in racing-line or centre-line format
    line: str = "raceline"  # circuit: raceline | centerline (sub-folder of paths.tracks_dir)
    smoothing_m: float = 0.3  # expected position noise of CSV samples; sets the spline smoothing
    closed: bool = True  # csv/circuit: the file is a closed loop (checked)

    def __post_init__(self):
        require(
            self.kind in ("sprint", "circle", "csv", "circuit"),
            f"track.kind must be sprint|circle|csv|circuit, got {self.kind!r}",
        )
        require(
            MIN_RADIUS_M <= self.radius_m <= MAX_CIRCLE_RADIUS_M,
            f"track.radius_m must be in [{MIN_RADIUS_M:g}, {MAX_CIRCLE_RADIUS_M:.0f}] m (no car turns tighter than "
            f"{MIN_RADIUS_M:g} m; at most a {MAX_LENGTH_M / 1e3:.0f} km loop), got {self.radius_m}",
        )
        require(self.line in ("raceline", "centerline"), f"track.line must be raceline|centerline, got {self.line!r}")
        require(self.smoothing_m >= 0, f"track.smoothing_m must be >= 0, got {self.smoothing_m}")
        require(self.kind != "csv" or bool(self.path), "track.path must be set for track=csv")


@dataclass
class Track:
    """Curvature over distance on a uniform grid; closed tracks wrap around (flying laps)."""

    name: str
    s: np.ndarray  # grid distance, s[0] = 0, s[-1] = length (closed: the point that equals s=0)
    kappa: np.ndarray  # signed curvature 1/m at s (left turn positive)
    closed: bool
    x: np.ndarray | None = None
    y: np.ndarray | None = None
    heading: np.ndarray = field(init=False)  # rad, integral of kappa

    def __post_init__(self):
        self.s = np.asarray(self.s, dtype=float)
        self.kappa = np.asarray(self.kappa, dtype=float)
        if self.s.ndim != 1 or self.s.shape != self.kappa.shape or len(self.s) < 2:
            raise TrackError(f"track {self.name!r}: s and kappa must be 1-D arrays of equal length >= 2")
        if not (np.all(np.isfinite(self.s)) and np.all(np.isfinite(self.kappa))):
            raise TrackError(f"track {self.name!r}: s or kappa contains NaN/inf")
        if np.any(np.diff(self.s) <= 0):
            raise TrackError(f"track {self.name!r}: s must increase strictly")
        steps = 0.5 * (self.kappa[1:] + self.kappa[:-1]) * np.diff(self.s)
        self.heading = np.concatenate([[0.0], np.cumsum(steps)])

        self._step = float(self.s[1] - self.s[0])
        self._uniform = bool(np.allclose(np.diff(self.s), self._step, rtol=1e-9, atol=1e-9))
        self._kappa_list = self.kappa.tolist()

    def curvature_at(self, s: float) -> float:
        """kappa at one float distance (fast path for the ODE right-hand side; same interpolation as curvature)."""
        if not self._uniform:
            return float(self.curvature(s))
        length = self.s[-1]
        s = s % length if self.closed else min(max(s, 0.0), length)
        x = s / self._step
        i = min(int(x), len(self._kappa_list) - 2)
        w = x - i
        return (1.0 - w) * self._kappa_list[i] + w * self._kappa_list[i + 1]

    @property
    def length(self) -> float:
        return float(self.s[-1])

    @property
    def turning_rad(self) -> float:
        """Total heading change; +/- 2 pi for a simple closed loop."""
        return float(self.heading[-1] - self.heading[0])

    def _wrap(self, s):
        s = np.asarray(s, dtype=float)
        return np.mod(s, self.length) if self.closed else np.clip(s, 0.0, self.length)

    def curvature(self, s):
        """kappa at distance(s) s (vectorised; wraps around on a closed track)."""
        return np.interp(self._wrap(s), self.s, self.kappa)

    def heading_at(self, s):
        return np.interp(self._wrap(s), self.s, self.heading)

    def max_abs_curvature_ahead(self, s: float, distance: float, samples: int = 12) -> float:
        """Largest |kappa| over [s, s + distance]: what a driver (or a predictive wing) sees coming."""
        ahead = s + np.linspace(0.0, max(distance, 0.0), samples)
        return float(np.max(np.abs(self.curvature(ahead))))

    def grid(self, step_m: float) -> tuple[np.ndarray, np.ndarray]:
        """Uniform nodes (s, kappa) with spacing close to step_m covering the whole track."""
        n = max(int(math.ceil(self.length / step_m)), 2)
        s = np.linspace(0.0, self.length, n + 1)
        return s, self.curvature(s)


def from_curvature(
    name: str, kappa_fn: Callable[[np.ndarray], np.ndarray], length_m: float, closed: bool = False
) -> Track:
    """Track from a curvature function kappa(s) (vectorised) sampled on the 1 m grid."""
    if not length_m > 0:
        raise TrackError(f"track {name!r}: length must be > 0, got {length_m}")
    n = max(int(math.ceil(length_m / GRID_STEP_M)), 2)
    s = np.linspace(0.0, length_m, n + 1)
    kappa = np.asarray(kappa_fn(s), dtype=float) * np.ones_like(s)
    return Track(name=name, s=s, kappa=kappa, closed=closed)


def sprint_curvature(s):
    """The source study's sprint: straight, slight curve, very tight curve, then straightening out to the finish."""
    s = np.asarray(s, dtype=float)
    kappa = np.zeros_like(s)
    kappa = np.where((s >= 100) & (s < 200), 1.0 / 250.0, kappa)  # slight curve
    kappa = np.where((s >= 200) & (s < 320), 1.0 / 35.0, kappa)  # very tight curve for 120 m
    fade = np.clip((400.0 - s) / 80.0, 0.0, 1.0)  # straighter and straighter: 1/120 -> 0 over 320..400 m
    kappa = np.where((s >= 320) & (s < 400), fade / 120.0, kappa)
    kappa = np.where(s >= 500, 1.0 / 2000.0, kappa)  # fully straight 400..500, then a faint bend to the finish
    return kappa


def sprint() -> Track:
    return from_curvature("sprint", sprint_curvature, SPRINT_LENGTH_M, closed=False)


def circle(radius_m: float, closed: bool = True) -> Track:
    """One lap of a circle of radius_m [m]: constant curvature 1/R [1/m], for closed-form checks.

    Raises TrackError for a radius outside [MIN_RADIUS_M, MAX_CIRCLE_RADIUS_M] (as ``track.radius_m``)."""
    if not (MIN_RADIUS_M <= radius_m <= MAX_CIRCLE_RADIUS_M):
        raise TrackError(f"circle radius_m must be in [{MIN_RADIUS_M:g}, {MAX_CIRCLE_RADIUS_M:.0f}] m, got {radius_m}")
    return from_curvature(
        f"circle_R{radius_m:g}", lambda s: np.full_like(s, 1.0 / radius_m), 2 * math.pi * radius_m, closed=closed
    )


def read_xy_lines(path: str | Path) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """x, y columns of a racing-line (`# x_m,y_m`) or centre-line (`# x_m,y_m,w_tr_right_m,w_tr_left_m`) file and
    the file's line number of every point (for the geometry checks' messages). Every malformed value is reported with
    file and line, so a broken export is found quickly."""
    path = Path(path)
    if not path.is_file():
        raise TrackError(f"track file not found: {path}")
    n_cols = None
    rows: list[tuple[float, float]] = []
    lines: list[int] = []
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        at = path.read_bytes()[: exc.start].count(b"\n") + 1
        raise TrackError(f"{path}:{at}: not a text (CSV) file") from None
    for lineno, raw in enumerate(text.split("\n"), start=1):  # "\n" only: the numbers are the file's lines
        line = raw.strip()
        if not line:
            continue
        if line.startswith("#"):
            header = [h.strip() for h in line.lstrip("#").split(",")]
            if header[:2] != ["x_m", "y_m"]:
                raise TrackError(f"{path}:{lineno}: header must start with 'x_m,y_m', got {line!r}")
            if len(header) not in (2, 4):
                raise TrackError(
                    f"{path}:{lineno}: expected racing-line (x_m,y_m) or centre-line "
                    f"(x_m,y_m,w_tr_right_m,w_tr_left_m) columns, got {line!r}"
                )
            n_cols = len(header)
            continue
        parts = [p.strip() for p in line.split(",")]
        if n_cols is None:  # no header: the first row's width says which format it is
            if len(parts) not in (2, 4):
                raise TrackError(
                    f"{path}:{lineno}: {len(parts)} comma-separated values and no header line: expected a racing "
                    "line (x_m,y_m) or a centre line (x_m,y_m,w_tr_right_m,w_tr_left_m); start the file with its "
                    f"header, e.g. '# x_m,y_m', got {line!r}"
                )
            n_cols = len(parts)
        if len(parts) != n_cols:
            raise TrackError(f"{path}:{lineno}: expected {n_cols} comma-separated values, got {len(parts)}: {line!r}")
        try:
            values = [float(p) for p in parts]
        except ValueError:
            raise TrackError(f"{path}:{lineno}: not a number in {line!r}") from None
        if not all(math.isfinite(v) for v in values):
            raise TrackError(f"{path}:{lineno}: NaN or infinite value in {line!r}")
        for column, width in zip(WIDTH_COLUMNS, values[2:]):
            if width < 0:
                raise TrackError(f"{path}:{lineno}: {column}={width:g} is negative (a track width is >= 0 m)")
        rows.append((values[0], values[1]))
        lines.append(lineno)
    if len(rows) < MIN_POINTS:
        raise TrackError(f"{path}: only {len(rows)} points; a track needs at least {MIN_POINTS}")
    xy = np.array(rows)
    return xy[:, 0], xy[:, 1], lines


def from_xy(
    name: str,
    x: np.ndarray,
    y: np.ndarray,
    smoothing_m: float = 0.3,
    closed: bool = True,
    source: str = "",
    lines: list[int] | None = None,
) -> Track:
    """Closed loop through x, y: periodic smoothing spline, analytic curvature, uniform 1 m resampling.

    Any closed loop whose curvature integrates to -1, 0 or +1 turns is accepted (a circuit either way round, or a
    figure-eight); the geometry checks (the limits above) name the file and line (`lines`: the file's line of every
    point). For a noisy line a larger smoothing is suggested only if it was tried and works.
    """
    where = source or name
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    lines = list(lines) if lines is not None else None

    def at(i: int) -> str:
        return f"{where}:{lines[i]}" if lines is not None else f"{where} (point {i + 1})"

    if len(x) < MIN_POINTS:
        raise TrackError(f"{where}: only {len(x)} points; a track needs at least {MIN_POINTS}")
    if not closed:
        raise TrackError(f"{where}: only closed loops are supported from x, y points (set track.closed=true)")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        bad = int(np.argmax(~(np.isfinite(x) & np.isfinite(y))))
        raise TrackError(f"{at(bad)}: NaN or infinite coordinate")
    far = (np.abs(x) > MAX_COORDINATE_M) | (np.abs(y) > MAX_COORDINATE_M)
    if np.any(far):
        bad = int(np.argmax(far))
        raise TrackError(
            f"{at(bad)}: coordinate ({x[bad]:g}, {y[bad]:g}) is beyond +-{MAX_COORDINATE_M / 1e3:.0f} km: "
            "not a circuit in metres (a unit or export error)"
        )
    if math.hypot(x[-1] - x[0], y[-1] - y[0]) < 1e-9:  # last point repeats the first
        x, y = x[:-1], y[:-1]
        lines = lines[:-1] if lines is not None else None
    steps = np.hypot(np.diff(x), np.diff(y))
    if np.any(steps < 1e-9):
        bad = int(np.argmax(steps < 1e-9))
        raise TrackError(f"{at(bad + 1)}: this point coincides with the previous one")
    spacing = float(np.median(steps))
    jumps = steps > MAX_STEP_FACTOR * spacing
    if np.any(jumps):
        bad = int(np.argmax(jumps))
        raise TrackError(
            f"{at(bad + 1)}: {steps[bad]:.1f} m from the previous point, {steps[bad] / spacing:.0f}x the median "
            f"spacing {spacing:.2f} m: a wild point or a missing stretch of the line"
        )
    gap = math.hypot(x[-1] - x[0], y[-1] - y[0])
    length_est = float(steps.sum()) + gap
    if length_est < MIN_LENGTH_M:
        raise TrackError(
            f"{where}: the loop is {length_est:.3g} m long (at least {MIN_LENGTH_M:g} m): not a circuit in metres "
            "(coordinates in km, or a sketch?)"
        )
    if length_est > MAX_LENGTH_M:
        raise TrackError(
            f"{where}: the loop is {length_est / 1e3:.0f} km long (at most {MAX_LENGTH_M / 1e3:.0f} km): "
            "not a circuit in metres"
        )
    if gap > CLOSURE_FACTOR * spacing:
        raise TrackError(
            f"{at(len(x) - 1)}: not a closed loop: the gap between the last and first points is {gap:.1f} m "
            f"(median spacing {spacing:.1f} m); a circuit file must come back to its start"
        )
    track, problem = _spline_loop(name, x, y, smoothing_m)
    if problem is None:
        turns = round(track.turning_rad / (2 * math.pi))
        if abs(turns) > 1:  # a lap goes round once (a figure-eight: zero); no smoothing changes that
            raise TrackError(
                f"{where}: the line goes round {abs(turns)} times before it closes; a lap file must go round once "
                "(keep one lap of the points)"
            )
        return track
    hint = f"no smoothing up to {max(SMOOTHING_TRIES_M):g} m repairs it: the file itself needs fixing"
    for larger in SMOOTHING_TRIES_M:
        if larger > smoothing_m and _spline_loop(name, x, y, larger)[1] is None:
            hint = (
                f"with track.smoothing_m={larger:g} (tried) it loads, at the cost of rounding its corners by about "
                f"that much: check the lap against a cleaner line"
            )
            break
    raise TrackError(f"{where}: the line is noisy or broken at smoothing_m={smoothing_m:g}: {problem}; {hint}")


def _spline_loop(name: str, x: np.ndarray, y: np.ndarray, smoothing_m: float) -> tuple[Track, str | None]:
    """The loop as a track, and None or what is wrong with its curvature (the caller refuses it then)."""
    n = len(x)
    try:
        tck, _ = interpolate.splprep(
            [np.append(x, x[0]), np.append(y, y[0])], s=n * smoothing_m**2, per=1, k=5, quiet=2
        )
    except ValueError as exc:  # pragma: no cover - the geometry checks above keep SciPy's inputs valid
        raise TrackError(f"{name}: the periodic spline fit failed ({exc})") from None
    u = np.linspace(0.0, 1.0, 20 * n + 1)
    dx, dy = interpolate.splev(u, tck, der=1)
    ddx, ddy = interpolate.splev(u, tck, der=2)
    speed = np.hypot(dx, dy)
    kappa_u = (dx * ddy - dy * ddx) / speed**3
    s_u = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(u))])
    length = float(s_u[-1])
    m = int(math.ceil(length / GRID_STEP_M))
    s = np.linspace(0.0, length, m + 1)
    kappa = np.interp(s, s_u, kappa_u)
    kappa[-1] = kappa[0]
    px, py = interpolate.splev(np.interp(s, s_u, u), tck)
    track = Track(name=name, s=s, kappa=kappa, closed=True, x=np.asarray(px), y=np.asarray(py))
    turns = track.turning_rad / (2 * math.pi)
    tight = float(np.max(np.abs(kappa_u)))
    if tight > 1.0 / MIN_RADIUS_M:
        i = int(np.argmax(np.abs(kappa_u)))
        return track, (
            f"its curvature has a spike (radius {1 / tight:.2f} m < {MIN_RADIUS_M:g} m) at s={s_u[i]:.0f} m, "
            f"near ({float(interpolate.splev(u[i], tck)[0]):.1f}, {float(interpolate.splev(u[i], tck)[1]):.1f})"
        )
    if abs(turns - round(turns)) > TURN_TOLERANCE:
        return track, f"its curvature integrates to {turns:.3f} turns, not a whole number"
    return track, None


def from_csv(path: str | Path, smoothing_m: float = 0.3, closed: bool = True, name: str | None = None) -> Track:
    x, y, lines = read_xy_lines(path)
    return from_xy(name or Path(path).stem, x, y, smoothing_m=smoothing_m, closed=closed, source=str(path), lines=lines)


def build_track(cfg: TrackConfig, tracks_dir: str | Path | None = None) -> Track:
    """The track of the validated ``track`` config group, as curvature [1/m] over distance [m] on a 1 m grid.

    Parameters
    ----------
    cfg : TrackConfig
        ``kind``: ``sprint`` (the study's 600 m open sprint), ``circle`` (``radius_m`` [m], within
        [MIN_RADIUS_M, MAX_CIRCLE_RADIUS_M]), ``csv`` (``path``: a racing-line or centre-line file, x, y [m]) or
        ``circuit`` (``name`` in ``tracks_dir``'s racelines/ or centerlines/, per ``line``); ``smoothing_m`` [m]:
        the expected position noise of a file's points.
    tracks_dir : str or Path, optional
        The folder of the circuits (``paths.tracks_dir``); needed for ``kind=circuit``.

    Returns
    -------
    Track
        Closed for circles (``laps_closed``), files and circuits (flying laps); open for the sprint.

    Raises
    ------
    TrackError
        A missing or malformed file (naming the file and line), an unknown circuit (listing the known ones).
    """
    if cfg.kind == "sprint":
        return sprint()
    if cfg.kind == "circle":
        return circle(cfg.radius_m, closed=cfg.laps_closed)
    if cfg.kind == "csv":
        assert cfg.path is not None  # TrackConfig requires it for kind=csv
        return from_csv(cfg.path, smoothing_m=cfg.smoothing_m, closed=cfg.closed)
    if tracks_dir is None:
        raise TrackError("track=circuit needs paths.tracks_dir")
    folder = Path(tracks_dir) / ("racelines" if cfg.line == "raceline" else "centerlines")
    path = folder / f"{cfg.name}.csv"
    if not path.is_file():
        known = sorted(p.stem for p in folder.glob("*.csv")) if folder.is_dir() else []
        raise TrackError(
            f"track.name={cfg.name!r}: no {path}; "
            f"known circuits: {', '.join(known) or '(none: check paths.tracks_dir)'}"
        )
    return from_csv(path, smoothing_m=cfg.smoothing_m, closed=cfg.closed, name=cfg.name)
