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
        require(self.radius_m > 0, f"track.radius_m must be > 0, got {self.radius_m}")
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
    heading: np.ndarray = field(default=None)  # type: ignore[arg-type]  # rad, integral of kappa

    def __post_init__(self):
        self.s = np.asarray(self.s, dtype=float)
        self.kappa = np.asarray(self.kappa, dtype=float)
        if self.s.ndim != 1 or self.s.shape != self.kappa.shape or len(self.s) < 2:
            raise TrackError(f"track {self.name!r}: s and kappa must be 1-D arrays of equal length >= 2")
        if not (np.all(np.isfinite(self.s)) and np.all(np.isfinite(self.kappa))):
            raise TrackError(f"track {self.name!r}: s or kappa contains NaN/inf")
        if np.any(np.diff(self.s) <= 0):
            raise TrackError(f"track {self.name!r}: s must increase strictly")
        if self.heading is None:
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
    """One lap of a circle: constant curvature 1/R, for closed-form checks."""
    if not (radius_m > 0 and math.isfinite(radius_m)):
        raise TrackError(f"circle radius_m must be a finite number > 0, got {radius_m}")
    return from_curvature(
        f"circle_R{radius_m:g}", lambda s: np.full_like(s, 1.0 / radius_m), 2 * math.pi * radius_m, closed=closed
    )


def read_xy_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """x, y columns of a racing-line (`# x_m,y_m`) or centre-line (`# x_m,y_m,w_tr_right_m,w_tr_left_m`) file.

    Every malformed value is reported with file and line, so a broken export is found quickly.
    """
    path = Path(path)
    if not path.is_file():
        raise TrackError(f"track file not found: {path}")
    n_cols = None
    rows: list[tuple[float, float]] = []
    with path.open() as handle:
        for lineno, raw in enumerate(handle, start=1):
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
            if n_cols is None:
                n_cols = len(parts)
            if len(parts) != n_cols or n_cols not in (2, 4):
                raise TrackError(
                    f"{path}:{lineno}: expected {n_cols} comma-separated values, got {len(parts)}: {line!r}"
                )
            try:
                values = [float(p) for p in parts]
            except ValueError:
                raise TrackError(f"{path}:{lineno}: not a number in {line!r}") from None
            if not all(math.isfinite(v) for v in values):
                raise TrackError(f"{path}:{lineno}: NaN or infinite value in {line!r}")
            rows.append((values[0], values[1]))
    if len(rows) < MIN_POINTS:
        raise TrackError(f"{path}: only {len(rows)} points; a track needs at least {MIN_POINTS}")
    xy = np.array(rows)
    return xy[:, 0], xy[:, 1]


def from_xy(
    name: str, x: np.ndarray, y: np.ndarray, smoothing_m: float = 0.3, closed: bool = True, source: str = ""
) -> Track:
    """Closed loop through x, y: periodic smoothing spline, analytic curvature, uniform 1 m resampling."""
    where = source or name
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if len(x) < MIN_POINTS:
        raise TrackError(f"{where}: only {len(x)} points; a track needs at least {MIN_POINTS}")
    if not closed:
        raise TrackError(f"{where}: only closed loops are supported from x, y points (set track.closed=true)")
    if math.hypot(x[-1] - x[0], y[-1] - y[0]) < 1e-9:  # last point repeats the first
        x, y = x[:-1], y[:-1]
    steps = np.hypot(np.diff(x), np.diff(y))
    spacing = float(np.median(steps))
    if np.any(steps < 1e-9):
        bad = int(np.argmax(steps < 1e-9))
        raise TrackError(f"{where}: points {bad + 1} and {bad + 2} coincide")
    gap = math.hypot(x[-1] - x[0], y[-1] - y[0])
    if gap > 3.0 * spacing:
        raise TrackError(
            f"{where}: not a closed loop: the gap between the last and first points is {gap:.1f} m "
            f"(median spacing {spacing:.1f} m); a circuit file must come back to its start"
        )
    n = len(x)
    tck, _ = interpolate.splprep([np.append(x, x[0]), np.append(y, y[0])], s=n * smoothing_m**2, per=1, k=5, quiet=2)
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
    if abs(abs(turns) - 1.0) > 0.05:
        raise TrackError(
            f"{where}: the curvature integrates to {turns:.3f} turns, not +/-1: "
            "the loop crosses itself or is too noisy (try a larger track.smoothing_m)"
        )
    return track


def from_csv(path: str | Path, smoothing_m: float = 0.3, closed: bool = True, name: str | None = None) -> Track:
    x, y = read_xy_csv(path)
    return from_xy(name or Path(path).stem, x, y, smoothing_m=smoothing_m, closed=closed, source=str(path))


def build_track(cfg: TrackConfig, tracks_dir: str | Path | None = None) -> Track:
    """Track from the validated `track` config (circuit files are read from paths.tracks_dir)."""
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
