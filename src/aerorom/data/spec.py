"""Dataset specs (the ``conf/dataset`` schema) and the XFOIL jobs and cost they imply."""

from __future__ import annotations

import os
import re as _re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.stats import qmc

from aerorom.config import require
from aerorom.data import coordinates, xfoil
from aerorom.data.naca import naca4_code, naca4_params, section_label


@dataclass
class FamilyConfig:
    """A Latin-hypercube sample of the NACA 4-digit design space, rounded to the code's digit grid."""

    n_airfoils: int = 24
    camber: list[float] = field(default_factory=lambda: [0.0, 0.06])
    camber_pos: list[float] = field(default_factory=lambda: [0.2, 0.6])
    thickness: list[float] = field(default_factory=lambda: [0.09, 0.18])
    seed: int = 0

    def __post_init__(self):
        require(self.n_airfoils >= 1, f"family.n_airfoils must be >= 1, got {self.n_airfoils}")
        for name, scale, top in (("camber", 100, 9), ("camber_pos", 10, 9), ("thickness", 100, 99)):
            lo_hi = getattr(self, name)
            require(
                len(lo_hi) == 2 and 0 <= lo_hi[0] <= lo_hi[1] <= top / scale,
                f"family.{name} must be [min, max] within [0, {top / scale:g}], got {list(lo_hi)}",
            )
        require(self.thickness[0] > 0, f"family.thickness must be > 0, got {list(self.thickness)}")
        require(
            self.camber_pos[0] > 0 or self.camber[1] == 0,
            f"family.camber_pos must be > 0 for cambered sections, got {list(self.camber_pos)}",
        )


@dataclass
class SectionConfig:
    """One NACA 4-digit section family: a list of cambers (fractional allowed) at a fixed position and thickness.

    Labels are ``NACA1.5412``-style for fractional cambers (see :mod:`aerorom.data.naca`); XFOIL gets those as
    XFOIL-identical coordinates (``LOAD`` + ``PANE``), whole-percent cambers as its built-in ``NACA`` command.
    """

    camber: list[float] = field(default_factory=list)
    camber_pos: float = 0.4
    thickness: float = 0.12

    def __post_init__(self):
        require(len(self.camber) > 0, "section.camber must list at least one camber (fraction of chord)")
        require(len(set(self.camber)) == len(self.camber), f"section.camber has repeated values: {list(self.camber)}")
        require(
            0 < self.camber_pos < 1 and abs(self.camber_pos * 10 - round(self.camber_pos * 10)) < 1e-6,
            f"section.camber_pos must be a multiple of 0.1 in (0, 1), got {self.camber_pos}",
        )
        require(
            0 < self.thickness < 1 and abs(self.thickness * 100 - round(self.thickness * 100)) < 1e-6,
            f"section.thickness must be a multiple of 0.01 in (0, 1), got {self.thickness}",
        )
        for c in self.camber:
            try:
                section_label(c, self.camber_pos, self.thickness)
            except ValueError as exc:
                raise ValueError(f"section.camber: {exc}") from None

    def labels(self) -> list[str]:
        return [section_label(c, self.camber_pos, self.thickness) for c in self.camber]


@dataclass
class CoordinateSectionConfig:
    """One section from its coordinate file with a plain flap at several deflections (``dataset.coordinate_section``).

    ``airfoil`` is a UIUC database name (``s1223``) or a Selig/Lednicer file path (see
    :mod:`aerorom.data.coordinates`); every polar is one (flap angle, Re) pair, the flap applied by XFOIL's
    ``GDES`` -> ``FLAP`` about a hinge at ``hinge_x`` [x/c] on the camber line
    (:func:`aerorom.data.xfoil.flap_commands`). ``flap_deg`` [deg] are the deflections, positive trailing edge down;
    0 is also run through ``FLAP`` (by 0 deg), so the undeflected polar is made like its neighbours.
    ``separated_below_deg`` [deg]: the angle below which the section's lower surface separates (S1223: -2 deg) and
    XFOIL's solution may jump from one flap angle to the next; the cleaning report counts that band apart
    (:data:`aerorom.data.prepare.BAND_COLUMNS`), its points are cleaned like any other.
    """

    airfoil: str = "s1223"
    hinge_x: float = xfoil.DEFAULT_HINGE_X
    flap_deg: list[float] = field(default_factory=list)
    separated_below_deg: float = -2.0

    def __post_init__(self):
        try:
            coordinates.read_coordinates(self.airfoil)
        except ValueError as exc:
            raise ValueError(f"dataset.coordinate_section.airfoil: {exc}") from None
        require(0 < self.hinge_x < 1, f"dataset.coordinate_section.hinge_x must be in (0, 1) (x/c), got {self.hinge_x}")
        flaps = list(self.flap_deg)
        require(len(flaps) > 0, "dataset.coordinate_section.flap_deg must list at least one deflection (deg)")
        require(len(set(flaps)) == len(flaps), f"dataset.coordinate_section.flap_deg has repeated values: {flaps}")
        bad = [d for d in flaps if not abs(d) <= xfoil.MAX_FLAP_DEG]
        require(
            not bad, f"dataset.coordinate_section.flap_deg {bad} outside +-{xfoil.MAX_FLAP_DEG:g} deg (XFOIL's FLAP)"
        )
        require(
            -30 <= self.separated_below_deg <= 30,
            f"dataset.coordinate_section.separated_below_deg must lie within [-30, 30] deg, "
            f"got {self.separated_below_deg}",
        )

    def label(self) -> str:
        """The section's label (polar file names, the tables' ``airfoil`` column): the coordinate file's stem."""
        return coordinates.section_name(self.airfoil)


ENGINE_KINDS = ("local", "dask")


@dataclass
class EngineConfig:
    """Where the XFOIL polars of a generation run (``dataset.engine``; never part of a polar's input digest).

    ``local`` (default): a thread pool here, ``dataset.workers`` XFOIL processes at once. ``dask``: a Dask
    ``distributed`` cluster (see :mod:`aerorom.data.distributed`): the scheduler at ``address``
    (``tcp://host:8786``), or with ``address: null`` a throwaway local cluster of ``workers`` single-threaded
    worker processes on 127.0.0.1 (0 = ``dataset.workers``, else all cores).
    """

    kind: str = "local"
    address: str | None = None
    workers: int = 0
    timeout_s: float = 30.0  # connecting to the scheduler / starting the local cluster

    def __post_init__(self):
        kinds = list(ENGINE_KINDS)
        require(self.kind in ENGINE_KINDS, f"dataset.engine.kind must be one of {kinds}, got {self.kind!r}")
        require(
            self.address is None or self.kind == "dask",
            f"dataset.engine.address={self.address!r} needs dataset.engine.kind=dask",
        )
        require(
            self.address is None or "://" in self.address,
            f"dataset.engine.address must be a scheduler address such as tcp://host:8786, got {self.address!r}",
        )
        require(self.workers >= 0, f"dataset.engine.workers must be >= 0, got {self.workers}")
        require(self.timeout_s > 0, f"dataset.engine.timeout_s must be > 0, got {self.timeout_s}")


@dataclass
class DatasetConfig:
    """Schema of ``conf/dataset/*.yaml``: which polars to compute and how to clean and split them."""

    name: str = "paper"
    airfoils: list[str] = field(default_factory=list)  # explicit NACA 4-digit codes
    family: FamilyConfig | None = None  # plus a sampled family of airfoils
    section: SectionConfig | None = None  # plus a camber family of one section (fractional cambers allowed)
    # or, alone: one section from its coordinate file at several flap angles (polars = flap x Re)
    coordinate_section: CoordinateSectionConfig | None = None
    re: list[float] = field(default_factory=list)
    alpha_min: float = -5.0
    alpha_max: float = 15.0
    alpha_step: float = 0.5
    ncrit: float = 9.0
    xfoil_iter: int = xfoil.DEFAULT_ITER
    xfoil_stop_after: int = xfoil.DEFAULT_STOP_AFTER  # consecutive non-converged angles that end a sweep branch
    timeout_s: float = 60.0  # per polar
    workers: int = 0  # parallel XFOIL processes; 0 = all cores
    engine: EngineConfig = field(default_factory=EngineConfig)  # where they run: local threads or a Dask cluster
    overwrite: bool = False  # re-run polars whose raw file already exists
    max_failed_polars: int = 0  # XFOIL failures (crash/timeout) tolerated; those polars are reported as missing
    test_re: list[float] = field(default_factory=list)
    # test also = every polar whose camber is in test_camber (test = camber in test_camber OR Re in test_re)
    test_camber: list[float] = field(default_factory=list)
    # val = every non-test polar whose camber is in val_camber OR whose Re is in val_re
    val_camber: list[float] = field(default_factory=list)
    # val = every training polar at these Re (held out by Re); when set, val_fraction is ignored
    val_re: list[float] = field(default_factory=list)
    val_fraction: float = 0.25  # used only when val_re and val_camber are empty: fraction of polars held out as val
    # with a coordinate_section: test also = every polar whose flap angle is in test_flap, val also = every non-test
    # polar whose flap angle is in val_flap (deg); val_flap also switches val_fraction off
    test_flap: list[float] = field(default_factory=list)
    val_flap: list[float] = field(default_factory=list)
    outlier_window: int = 3
    outlier_mad: float = 6.0
    outlier_min_cl: float = 0.03
    outlier_min_log_cd: float = 0.1
    outlier_max_flags: int = 3  # per polar and quantity (cl, log cd): a stalled polar is not one long jump

    def __post_init__(self):
        require(
            bool(_re.fullmatch(r"[A-Za-z0-9_.-]+", self.name)),
            f"dataset.name must be a plain file name, got {self.name!r}",
        )
        for code in self.airfoils:
            try:
                naca4_params(code)
            except ValueError as exc:
                raise ValueError(f"dataset.airfoils: {exc}") from None
        require(
            bool(self.airfoils) or self.family is not None or self.section is not None or self.has_flaps,
            "dataset needs 'airfoils', a 'family' or a 'section'",
        )
        require(
            not self.has_flaps or not (self.airfoils or self.family is not None or self.section is not None),
            "dataset.coordinate_section cannot be combined with dataset.airfoils, family or section "
            "(a flapped dataset is one section at its flap angles)",
        )
        require(
            len(self.re) > 0 and all(r > 0 for r in self.re), f"dataset.re must be positive values, got {list(self.re)}"
        )
        require(len(set(self.re)) == len(self.re), f"dataset.re has repeated values: {list(self.re)}")
        require(self.alpha_step > 0, f"dataset.alpha_step must be > 0, got {self.alpha_step}")
        require(self.alpha_min <= self.alpha_max, f"dataset.alpha_min={self.alpha_min} > alpha_max={self.alpha_max}")
        require(-30 <= self.alpha_min and self.alpha_max <= 30, "dataset alpha range must lie within [-30, 30] deg")
        n_steps = (self.alpha_max - self.alpha_min) / self.alpha_step
        require(
            abs(n_steps - round(n_steps)) < 1e-6,
            f"dataset.alpha_step={self.alpha_step} does not divide [{self.alpha_min}, {self.alpha_max}]",
        )
        require(0 < self.ncrit <= 20, f"dataset.ncrit must be in (0, 20], got {self.ncrit}")
        require(self.xfoil_iter >= 1, f"dataset.xfoil_iter must be >= 1, got {self.xfoil_iter}")
        require(self.xfoil_stop_after >= 1, f"dataset.xfoil_stop_after must be >= 1, got {self.xfoil_stop_after}")
        require(self.timeout_s > 0, f"dataset.timeout_s must be > 0, got {self.timeout_s}")
        require(self.workers >= 0, f"dataset.workers must be >= 0, got {self.workers}")
        require(self.max_failed_polars >= 0, f"dataset.max_failed_polars must be >= 0, got {self.max_failed_polars}")
        unknown = [r for r in self.test_re if r not in self.re]
        require(not unknown, f"dataset.test_re {unknown} not in dataset.re {list(self.re)}")
        require(len(self.test_re) < len(self.re), "dataset.test_re must leave at least one training Re")
        require(0 <= self.val_fraction < 1, f"dataset.val_fraction must be in [0, 1), got {self.val_fraction}")
        require(len(set(self.val_re)) == len(self.val_re), f"dataset.val_re has repeated values: {list(self.val_re)}")
        unknown = [r for r in self.val_re if r not in self.re]
        require(not unknown, f"dataset.val_re {unknown} not in dataset.re {list(self.re)}")
        overlap = [r for r in self.val_re if r in self.test_re]
        require(not overlap, f"dataset.val_re {overlap} is also in dataset.test_re (val must come from training Re)")
        require(
            len(self.val_re) + len(self.test_re) < len(self.re),
            f"dataset.val_re {list(self.val_re)} with test_re {list(self.test_re)} leaves no training Re "
            f"in dataset.re {list(self.re)}",
        )
        self._check_cambers()
        self._check_flaps()
        require(self.outlier_max_flags >= 0, f"dataset.outlier_max_flags must be >= 0, got {self.outlier_max_flags}")
        require(self.outlier_window >= 2, f"dataset.outlier_window must be >= 2, got {self.outlier_window}")
        require(self.outlier_mad > 0, f"dataset.outlier_mad must be > 0, got {self.outlier_mad}")
        require(self.outlier_min_cl >= 0 and self.outlier_min_log_cd >= 0, "dataset outlier floors must be >= 0")

    def _check_cambers(self) -> None:
        held_out = [*self.test_camber, *self.val_camber]
        if not held_out:
            return
        require(
            self.section is not None,
            f"dataset.test_camber/val_camber {held_out} need a 'section' (the cambers they pick from)",
        )
        assert self.section is not None
        cambers = list(self.section.camber)
        for key in ("test_camber", "val_camber"):
            values = list(getattr(self, key))
            require(len(set(values)) == len(values), f"dataset.{key} has repeated values: {values}")
            unknown = [c for c in values if not any(abs(c - s) < 1e-9 for s in cambers)]
            require(not unknown, f"dataset.{key} {unknown} not in dataset.section.camber {cambers}")
        overlap = [c for c in self.val_camber if any(abs(c - t) < 1e-9 for t in self.test_camber)]
        require(not overlap, f"dataset.val_camber {overlap} is also in dataset.test_camber")
        require(
            len(set(held_out)) < len(cambers) or bool(self.airfoils) or self.family is not None,
            f"dataset.test_camber {list(self.test_camber)} with val_camber {list(self.val_camber)} leaves no "
            f"training camber in dataset.section.camber {cambers}",
        )

    @property
    def has_flaps(self) -> bool:
        """True for a coordinate section at its flap angles (its tables carry a ``flap_deg`` column)."""
        return self.coordinate_section is not None

    def _check_flaps(self) -> None:
        held_out = [*self.test_flap, *self.val_flap]
        if not held_out:
            return
        require(
            self.coordinate_section is not None,
            f"dataset.test_flap/val_flap {held_out} need a 'coordinate_section' (the flap angles they pick from)",
        )
        assert self.coordinate_section is not None
        flaps = list(self.coordinate_section.flap_deg)
        for key in ("test_flap", "val_flap"):
            values = list(getattr(self, key))
            require(len(set(values)) == len(values), f"dataset.{key} has repeated values: {values}")
            unknown = [d for d in values if not any(abs(d - f) < 1e-9 for f in flaps)]
            require(not unknown, f"dataset.{key} {unknown} not in dataset.coordinate_section.flap_deg {flaps}")
        overlap = [d for d in self.val_flap if any(abs(d - t) < 1e-9 for t in self.test_flap)]
        require(not overlap, f"dataset.val_flap {overlap} is also in dataset.test_flap")
        require(
            len(set(held_out)) < len(flaps),
            f"dataset.test_flap {list(self.test_flap)} with val_flap {list(self.val_flap)} leaves no training flap "
            f"angle in dataset.coordinate_section.flap_deg {flaps}",
        )


def alphas(spec: DatasetConfig) -> np.ndarray:
    """The requested angle grid (deg), rounded so that repeated runs produce identical XFOIL input."""
    n = int(round((spec.alpha_max - spec.alpha_min) / spec.alpha_step)) + 1
    return np.round(spec.alpha_min + spec.alpha_step * np.arange(n), 6)


def airfoils(spec: DatasetConfig) -> list[str]:
    """Explicit airfoils, the family sample, then the section's cambers (duplicates removed, order stable); for a
    coordinate section its one label."""
    if spec.coordinate_section is not None:
        return [spec.coordinate_section.label()]
    codes = [section_label(*naca4_params(c)) for c in spec.airfoils]
    if spec.family is not None:
        codes += sample_family(spec.family)
    if spec.section is not None:
        codes += spec.section.labels()
    return list(dict.fromkeys(codes))


def sample_family(family: FamilyConfig) -> list[str]:
    """Seeded Latin-hypercube sample over (camber, camber_pos, thickness), snapped to valid NACA 4-digit codes.

    Each dimension's range is split into its digit levels; the hypercube's strata spread the sample evenly
    over every level. Collisions after snapping are dropped, so slightly fewer codes may come back.
    """
    levels = [
        np.arange(round(lo * s), round(hi * s) + 1) / s
        for (lo, hi), s in ((family.camber, 100), (family.camber_pos, 10), (family.thickness, 100))
    ]
    unit = qmc.LatinHypercube(d=3, rng=np.random.default_rng(family.seed)).random(family.n_airfoils)
    codes = []
    for u in unit:
        m, p, t = (lv[min(int(x * len(lv)), len(lv) - 1)] for x, lv in zip(u, levels))
        codes.append(naca4_code(m, p if m > 0 else 0.0, t))
    return list(dict.fromkeys(codes))


def jobs(spec: DatasetConfig, raw_dir: str | os.PathLike) -> list[xfoil.PolarJob]:
    """Every (airfoil, Re) polar of the spec, writing to ``raw_dir/<AIRFOIL>_Re<int>_N<ncrit>.pol``; for a coordinate
    section every (flap angle, Re) polar, flap-major, writing to ``raw_dir/<section>_F<deg>_Re<int>_N<ncrit>.pol``."""
    grid = tuple(float(a) for a in alphas(spec))
    section = spec.coordinate_section
    polars: list[tuple[str, float | None, float, float]]
    if section is not None:
        polars = [(section.airfoil, float(d), section.hinge_x, r) for d in section.flap_deg for r in spec.re]
    else:
        polars = [(a, None, xfoil.DEFAULT_HINGE_X, r) for a in airfoils(spec) for r in spec.re]
    return [
        xfoil.PolarJob(
            airfoil=a,
            re=float(r),
            alphas=grid,
            out_path=Path(raw_dir) / xfoil.polar_filename(a, r, spec.ncrit, flap, hinge),
            ncrit=spec.ncrit,
            timeout_s=spec.timeout_s,
            iter=spec.xfoil_iter,
            stop_after=spec.xfoil_stop_after,
            flap_deg=flap,
            hinge_x=hinge,
        )
        for a, flap, hinge, r in polars
    ]


#: XFOIL's cost per requested point [s, one process, start-up included] for a coordinate section: the S1223 swept
#: -8..20 deg into stall took 0.10-0.15 s a point (XFOIL iterates to its limit on the separated points at both ends
#: of the sweep) against 0.042 s (``xfoil.TYPICAL_SECONDS_PER_POINT``) for the NACA 4-digit sections.
COORDINATE_SECONDS_PER_POINT = 0.13


def estimate_cost(spec: DatasetConfig, workers: int | None = None) -> dict[str, float]:
    """Points, polars and the expected wall time, from the typical per-point cost of XFOIL on this machine.

    Parameters
    ----------
    spec : DatasetConfig
        The dataset: its polars are airfoils x Re, or flap angles x Re for a coordinate section.
    workers : int, optional
        XFOIL processes at once; default the engine's or ``spec.workers``, else all cores.

    Returns
    -------
    dict
        ``polars``, ``points`` (polars x angles), ``cpu_s`` [s] (points x ``xfoil.TYPICAL_SECONDS_PER_POINT``, or
        :data:`COORDINATE_SECONDS_PER_POINT` for a coordinate section), ``workers`` and ``wall_s`` [s].
    """
    local_cluster = spec.engine.kind == "dask" and spec.engine.address is None
    workers = workers or (spec.engine.workers if local_cluster else 0) or spec.workers or os.cpu_count() or 1
    n_polars = len(jobs(spec, "."))
    n_points = n_polars * len(alphas(spec))
    per_point = xfoil.TYPICAL_SECONDS_PER_POINT if spec.coordinate_section is None else COORDINATE_SECONDS_PER_POINT
    cpu_s = n_points * per_point
    return {
        "polars": n_polars,
        "points": n_points,
        "cpu_s": cpu_s,
        "workers": workers,
        "wall_s": cpu_s / min(workers, max(n_polars, 1)),
    }
