"""Datasets of XFOIL polars: specs (the ``conf/dataset`` schema), generation, cleaning, outlier flags, splits.

Pipeline: :func:`generate` runs XFOIL for every (airfoil, Re) of a spec into ``raw_dir``; :func:`prepare` parses
those raw polars into one table, drops rows that cannot be used (NaN, duplicates, cd <= 0), flags points that
break their polar's smoothness, and assigns each row to train/val/test:

* test = every polar at a Reynolds number in ``test_re`` (the source study holds out Re = 1e6);
* val, by Reynolds number (``val_re`` set): every training polar at the Re in ``val_re``. This mimics the test
  condition, extrapolating to a higher Re the model has not seen (validation on the highest training Re for a
  test at a higher one); ``val_fraction`` is then ignored (``val_re`` wins);
* val, by polar (``val_re`` empty): a seeded hold-out of whole (airfoil, Re) polars from the training Reynolds
  numbers. Whole polars, not single angles, because neighbouring angles 0.5 deg apart are nearly identical:
  validating on them would measure interpolation and reward overfitting. The chosen polars use distinct airfoils
  and distinct Re where possible, so every airfoil and every training Re keeps data in train. This measures
  interpolation between training Re and was found not to predict the error of a Re extrapolation.

Outliers (flagged, kept in ``all.csv``, excluded from the splits): each point is compared with a quadratic fitted
through its neighbours within ``outlier_window`` positions on either side, the point itself left out. ``cl`` is
compared directly and ``cd`` through ``log(cd)`` (so drag is judged relatively). A point is an outlier when
its residual exceeds ``outlier_mad`` robust standard deviations (1.4826 x median absolute residual of the polar)
*and* an absolute floor (``outlier_min_cl``, ``outlier_min_log_cd``), so that very smooth polars, whose MAD is
tiny, do not get their ordinary curvature flagged. The worst point is flagged first and the fits are redone
without it, until no point exceeds the limit, so one jump does not drag its neighbours along.
"""

from __future__ import annotations

import json
import math
import os
import re as _re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np
import pandas as pd
from scipy.stats import qmc

from aerorom import xfoil
from aerorom.config import require
from aerorom.io import write_csv, write_json
from aerorom.polars import PolarFormatError, parse_polar

#: Columns of the processed tables (the data contract in docs/ARCHITECTURE.md).
COLUMNS = ["airfoil", "camber", "camber_pos", "thickness", "re", "ncrit", "alpha_deg", "cl", "cd", "cdp", "cm",
           "xtr_top", "xtr_bot", "outlier", "split"]
#: Why a row can be dropped, in the order the rules are applied (columns of cleaning_report.csv).
DROP_REASONS = ["nan", "duplicate", "nonpositive_cd"]
#: Beside the raw polars: which XFOIL input produced each file (see :func:`generate`).
MANIFEST_NAME = "xfoil_inputs.json"

_NACA4 = _re.compile(r"^\s*NACA\s*(\d)(\d)(\d\d)\s*$", _re.IGNORECASE)
_RE_TOLERANCE = 5e-3  # XFOIL prints Re with 4 significant digits


# ----------------------------------------------------------------------------------------------------------------
# NACA 4-digit codes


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
    for name, value, scale, top in (("camber", camber, 100, 9), ("camber_pos", camber_pos, 10, 9),
                                    ("thickness", thickness, 100, 99)):
        level = round(value * scale) if math.isfinite(value) else -1
        if not (level >= 0 and abs(value * scale - level) < 1e-6 and level <= top):
            raise ValueError(f"{name}={value!r} cannot be written as a NACA 4-digit code "
                             f"(needs a multiple of {1 / scale:g} in [0, {top / scale:g}])")
        digits.append(level)
    m, p, t = digits
    if m == 0:
        p = 0  # symmetric section: the position digit is meaningless, XFOIL's convention is 00xx
    elif p == 0:
        raise ValueError(f"camber={camber} needs a non-zero camber_pos")
    if t == 0:
        raise ValueError("thickness must be > 0")
    return f"NACA{m}{p}{t:02d}"


# ----------------------------------------------------------------------------------------------------------------
# Specs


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
            require(len(lo_hi) == 2 and 0 <= lo_hi[0] <= lo_hi[1] <= top / scale,
                    f"family.{name} must be [min, max] within [0, {top / scale:g}], got {list(lo_hi)}")
        require(self.thickness[0] > 0, f"family.thickness must be > 0, got {list(self.thickness)}")
        require(self.camber_pos[0] > 0 or self.camber[1] == 0,
                f"family.camber_pos must be > 0 for cambered sections, got {list(self.camber_pos)}")


@dataclass
class DatasetConfig:
    """Schema of ``conf/dataset/*.yaml``: which polars to compute and how to clean and split them."""

    name: str = "paper"
    airfoils: list[str] = field(default_factory=list)  # explicit NACA 4-digit codes
    family: Optional[FamilyConfig] = None  # plus a sampled family of airfoils
    re: list[float] = field(default_factory=list)
    alpha_min: float = -5.0
    alpha_max: float = 15.0
    alpha_step: float = 0.5
    ncrit: float = 9.0
    xfoil_iter: int = xfoil.DEFAULT_ITER
    xfoil_stop_after: int = xfoil.DEFAULT_STOP_AFTER  # consecutive non-converged angles that end a sweep branch
    timeout_s: float = 60.0  # per polar
    workers: int = 0  # parallel XFOIL processes; 0 = all cores
    overwrite: bool = False  # re-run polars whose raw file already exists
    max_failed_polars: int = 0  # XFOIL failures (crash/timeout) tolerated; those polars are reported as missing
    test_re: list[float] = field(default_factory=list)
    # val = every training polar at these Re (held out by Re); when set, val_fraction is ignored
    val_re: list[float] = field(default_factory=list)
    val_fraction: float = 0.25  # used only when val_re is empty: fraction of training polars held out as val
    outlier_window: int = 3
    outlier_mad: float = 6.0
    outlier_min_cl: float = 0.03
    outlier_min_log_cd: float = 0.1

    def __post_init__(self):
        require(bool(_re.fullmatch(r"[A-Za-z0-9_.-]+", self.name)), f"dataset.name must be a plain file name, got {self.name!r}")
        for code in self.airfoils:
            try:
                naca4_params(code)
            except ValueError as exc:
                raise ValueError(f"dataset.airfoils: {exc}") from None
        require(bool(self.airfoils) or self.family is not None, "dataset needs 'airfoils' or a 'family'")
        require(len(self.re) > 0 and all(r > 0 for r in self.re), f"dataset.re must be positive values, got {list(self.re)}")
        require(len(set(self.re)) == len(self.re), f"dataset.re has repeated values: {list(self.re)}")
        require(self.alpha_step > 0, f"dataset.alpha_step must be > 0, got {self.alpha_step}")
        require(self.alpha_min <= self.alpha_max, f"dataset.alpha_min={self.alpha_min} > alpha_max={self.alpha_max}")
        require(-30 <= self.alpha_min and self.alpha_max <= 30, "dataset alpha range must lie within [-30, 30] deg")
        n_steps = (self.alpha_max - self.alpha_min) / self.alpha_step
        require(abs(n_steps - round(n_steps)) < 1e-6,
                f"dataset.alpha_step={self.alpha_step} does not divide [{self.alpha_min}, {self.alpha_max}]")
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
        require(len(self.val_re) + len(self.test_re) < len(self.re),
                f"dataset.val_re {list(self.val_re)} with test_re {list(self.test_re)} leaves no training Re "
                f"in dataset.re {list(self.re)}")
        require(self.outlier_window >= 2, f"dataset.outlier_window must be >= 2, got {self.outlier_window}")
        require(self.outlier_mad > 0, f"dataset.outlier_mad must be > 0, got {self.outlier_mad}")
        require(self.outlier_min_cl >= 0 and self.outlier_min_log_cd >= 0, "dataset outlier floors must be >= 0")


def alphas(spec: DatasetConfig) -> np.ndarray:
    """The requested angle grid (deg), rounded so that repeated runs produce identical XFOIL input."""
    n = int(round((spec.alpha_max - spec.alpha_min) / spec.alpha_step)) + 1
    return np.round(spec.alpha_min + spec.alpha_step * np.arange(n), 6)


def airfoils(spec: DatasetConfig) -> list[str]:
    """Explicit airfoils followed by the family sample (duplicates removed, order stable)."""
    codes = [naca4_code(*naca4_params(c)) for c in spec.airfoils]
    if spec.family is not None:
        codes += sample_family(spec.family)
    return list(dict.fromkeys(codes))


def sample_family(family: FamilyConfig) -> list[str]:
    """Seeded Latin-hypercube sample over (camber, camber_pos, thickness), snapped to valid NACA 4-digit codes.

    Each dimension's range is split into its digit levels; the hypercube's strata spread the sample evenly
    over every level. Collisions after snapping are dropped, so slightly fewer codes may come back.
    """
    levels = [np.arange(round(lo * s), round(hi * s) + 1) / s
              for (lo, hi), s in ((family.camber, 100), (family.camber_pos, 10), (family.thickness, 100))]
    unit = qmc.LatinHypercube(d=3, rng=np.random.default_rng(family.seed)).random(family.n_airfoils)
    codes = []
    for u in unit:
        m, p, t = (lv[min(int(x * len(lv)), len(lv) - 1)] for x, lv in zip(u, levels))
        codes.append(naca4_code(m, p if m > 0 else 0.0, t))
    return list(dict.fromkeys(codes))


def polar_path(raw_dir: str | os.PathLike, airfoil: str, re: float, ncrit: float) -> Path:
    return Path(raw_dir) / xfoil.polar_filename(airfoil, re, ncrit)


def jobs(spec: DatasetConfig, raw_dir: str | os.PathLike) -> list[xfoil.PolarJob]:
    """Every (airfoil, Re) polar of the spec, writing to ``raw_dir/<AIRFOIL>_Re<int>_N<ncrit>.pol``."""
    grid = tuple(float(a) for a in alphas(spec))
    return [xfoil.PolarJob(airfoil=a, re=float(r), alphas=grid, out_path=polar_path(raw_dir, a, r, spec.ncrit),
                           ncrit=spec.ncrit, timeout_s=spec.timeout_s, iter=spec.xfoil_iter,
                           stop_after=spec.xfoil_stop_after)
            for a in airfoils(spec) for r in spec.re]


def estimate_cost(spec: DatasetConfig, workers: int | None = None) -> dict[str, float]:
    """Points, polars and the expected wall time, from the typical per-point cost of XFOIL on this machine."""
    workers = workers or spec.workers or os.cpu_count() or 1
    n_polars = len(airfoils(spec)) * len(spec.re)
    n_points = n_polars * len(alphas(spec))
    cpu_s = n_points * xfoil.TYPICAL_SECONDS_PER_POINT
    return {"polars": n_polars, "points": n_points, "cpu_s": cpu_s,
            "workers": workers, "wall_s": cpu_s / min(workers, max(n_polars, 1))}


# ----------------------------------------------------------------------------------------------------------------
# Generation


@dataclass
class GenerateResult:
    paths: list[Path]  # every raw polar of the spec, in job order
    results: list[xfoil.PolarResult]  # the polars actually run now (others already existed)
    failures: list[tuple[xfoil.PolarJob, xfoil.XfoilError]] = field(default_factory=list)  # tolerated ones

    @property
    def summary(self) -> dict[str, float]:
        points = sum(len(r.job.alphas) for r in self.results)
        solve_s = [t for r in self.results for t in r.run.point_seconds.values()]
        out = {"polars_total": len(self.paths), "polars_run": len(self.results),
               "polars_skipped": len(self.paths) - len(self.results) - len(self.failures),
               "polars_failed": len(self.failures), "points_requested_run": points,
               "points_not_converged_run": sum(len(r.run.failed) for r in self.results),
               "points_abandoned_run": sum(len(r.run.skipped) for r in self.results)}
        if points:
            xfoil_s = sum(r.seconds for r in self.results)
            out["xfoil_seconds_total"] = xfoil_s
            out["xfoil_seconds_per_point"] = xfoil_s / points  # whole processes, start-up included
            out["xfoil_solve_seconds_per_point"] = sum(solve_s) / len(solve_s)  # ALFA to prompt, per attempt
        return out


def generate(spec: DatasetConfig, raw_dir: str | os.PathLike, progress: bool = True) -> GenerateResult:
    """Run XFOIL for every polar of ``spec`` into ``raw_dir``, skipping polars that are already up to date.

    ``raw_dir/xfoil_inputs.json`` records, per polar file, the digest of the XFOIL input that produced it; a
    polar is re-run when its input changed (angles, Ncrit, ITER...), when it has no record, or always with
    ``spec.overwrite``. A kept file must also still match the spec in its header, otherwise this fails and says
    to re-run with ``dataset.overwrite=true``. Polar files of this dataset that the spec no longer lists are
    removed, so the directory always holds exactly the spec's polars. Up to ``spec.max_failed_polars`` XFOIL
    failures are tolerated (wide families contain sections XFOIL cannot solve at low Re); their raw file is
    absent afterwards and :func:`prepare` reports them as missing.
    """
    raw_dir = Path(raw_dir)
    todo = jobs(spec, raw_dir)
    record = _read_manifest(raw_dir)
    pending = []
    for job in todo:
        up_to_date = record.get(job.out_path.name) == xfoil.input_digest(job)
        if job.out_path.exists() and up_to_date and not spec.overwrite:
            hint = "re-run with dataset.overwrite=true to regenerate it"
            try:
                existing = parse_polar(job.out_path)
            except PolarFormatError as exc:
                raise PolarFormatError(exc.path, exc.line, f"{exc.problem}; {hint}") from None
            _check_raw(job, existing, hint=hint)
        else:
            pending.append(job)
    try:
        results, failures = xfoil.run_polars(pending, workers=spec.workers or None, progress=progress), []
    except xfoil.XfoilBatchError as err:
        if len(err.failures) > spec.max_failed_polars:
            raise
        results, failures = err.results, err.failures
        for job, _ in failures:
            job.out_path.unlink(missing_ok=True)  # an old file would no longer match this run
    wanted = {j.out_path.name for j in todo}
    for orphan in sorted(raw_dir.glob("*.pol")):
        if orphan.name not in wanted:
            print(f"removing {orphan}: not a polar of dataset '{spec.name}' any more")
            orphan.unlink()
    write_json(raw_dir / MANIFEST_NAME, {j.out_path.name: xfoil.input_digest(j) for j in todo if j.out_path.exists()})
    return GenerateResult(paths=[j.out_path for j in todo], results=results, failures=failures)


def _read_manifest(raw_dir: Path) -> dict[str, str]:
    path = raw_dir / MANIFEST_NAME
    if not path.exists():
        return {}
    try:
        record = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}, line {exc.lineno}: not valid JSON ({exc.msg}); delete it to regenerate "
                         f"every polar of this dataset") from None
    if not isinstance(record, dict):
        raise ValueError(f"{path}: expected a JSON object {{polar file: input digest}}")
    return record


def _check_raw(job: xfoil.PolarJob, frame: pd.DataFrame, hint: str) -> None:
    meta = frame.attrs
    problems = []
    if meta["airfoil"].replace(" ", "").upper() != job.airfoil.upper():
        problems.append(f"airfoil {meta['airfoil']!r} != {job.airfoil!r}")
    if abs(meta["re"] - job.re) > _RE_TOLERANCE * job.re:
        problems.append(f"Re {meta['re']:.4g} != {job.re:.4g}")
    if abs(meta["ncrit"] - job.ncrit) > 1e-3:
        problems.append(f"Ncrit {meta['ncrit']:g} != {job.ncrit:g}")
    grid = np.asarray(job.alphas)
    off = [a for a in frame["alpha"].dropna() if np.min(np.abs(grid - a)) > 1e-3]
    if off:
        problems.append(f"angles {off[:5]} are not on the requested grid")
    if problems:
        raise ValueError(f"{job.out_path} does not match the dataset spec: {'; '.join(problems)}; {hint}")


# ----------------------------------------------------------------------------------------------------------------
# Cleaning


def clean_polar(frame: pd.DataFrame) -> tuple[pd.DataFrame, dict[str, int]]:
    """Drop unusable rows of one polar (in the order of :data:`DROP_REASONS`), sorted by angle.

    ``frame`` has the processed column names. Returns the kept rows and the number dropped per reason.
    A repeated angle keeps its first row: XFOIL writes the upward branch first, started from the attached
    solution at 0 deg.
    """
    counts = {}
    values = ["alpha_deg", "cl", "cd", "cdp", "cm", "xtr_top", "xtr_bot"]
    bad = frame[values].isna().any(axis=1) | ~np.isfinite(frame[values].to_numpy(float)).all(axis=1)
    counts["nan"] = int(bad.sum())
    frame = frame[~bad]
    dup = frame.duplicated(subset=["alpha_deg"], keep="first")
    counts["duplicate"] = int(dup.sum())
    frame = frame[~dup]
    nonpositive = frame["cd"] <= 0
    counts["nonpositive_cd"] = int(nonpositive.sum())
    frame = frame[~nonpositive]
    return frame.sort_values("alpha_deg", kind="stable").reset_index(drop=True), counts


def loo_residuals(x: np.ndarray, y: np.ndarray, window: int, exclude: np.ndarray | None = None) -> np.ndarray:
    """Residual of each point against a quadratic through its ``window`` nearest usable neighbours per side.

    The point itself and points in ``exclude`` are left out of every fit. NaN where fewer than 4 neighbours exist
    (nothing to judge against).
    """
    usable = np.flatnonzero(~exclude) if exclude is not None else np.arange(len(x))
    out = np.full(len(x), np.nan)
    for i in range(len(x)):
        below = usable[usable < i][-window:]
        above = usable[usable > i][:window]
        nb = np.concatenate([below, above])
        if len(nb) < 4:
            continue
        coef = np.polyfit(x[nb] - x[i], y[nb], 2)
        out[i] = y[i] - coef[-1]
    return out


def flag_outliers(frame: pd.DataFrame, spec: DatasetConfig) -> np.ndarray:
    """Boolean mask of points breaking the polar's smoothness in cl or log(cd) (rule in the module docstring).

    Flags one point at a time, worst first, and refits without it, so a jump does not also condemn the
    neighbours whose fits it spoiled.
    """
    x = frame["alpha_deg"].to_numpy(float)
    mask = np.zeros(len(x), dtype=bool)
    for y, floor in ((frame["cl"].to_numpy(float), spec.outlier_min_cl),
                     (np.log(frame["cd"].to_numpy(float)), spec.outlier_min_log_cd)):
        first = loo_residuals(x, y, spec.outlier_window)
        finite = np.isfinite(first)
        if finite.sum() < 5:
            continue
        limit = max(spec.outlier_mad * 1.4826 * np.median(np.abs(first[finite])), floor)
        flagged = np.zeros(len(x), dtype=bool)
        while True:
            r = np.abs(loo_residuals(x, y, spec.outlier_window, exclude=flagged))
            r[flagged | ~np.isfinite(r)] = 0.0
            worst = int(np.argmax(r))
            if r[worst] <= limit:
                break
            flagged[worst] = True
        mask |= flagged
    return mask


# ----------------------------------------------------------------------------------------------------------------
# Splits


def choose_val_polars(polars: list[tuple[str, float]], fraction: float, seed: int) -> set[tuple[str, float]]:
    """Seeded choice of ``round(fraction * n)`` whole polars (at least 1 if fraction > 0 and n > 1).

    Greedy over a seeded shuffle: a polar is taken only if its airfoil and its Re are not yet in val, so the
    hold-out spreads over airfoils and Re; the constraint is relaxed only when it cannot be met.
    """
    n_val = min(len(polars) - 1, max(1, round(fraction * len(polars)))) if fraction > 0 and len(polars) > 1 else 0
    order = [polars[i] for i in np.random.default_rng(seed).permutation(len(polars))]
    chosen: list[tuple[str, float]] = []
    for strict in (True, False):
        for polar in order:
            if len(chosen) == n_val:
                break
            if polar in chosen:
                continue
            if strict and any(polar[0] == c[0] or polar[1] == c[1] for c in chosen):
                continue
            chosen.append(polar)
    return set(chosen)


def assign_splits(table: pd.DataFrame, spec: DatasetConfig, seed: int) -> pd.Series:
    """train / val / test label per row (see the module docstring for the rule; ``val_re`` wins over
    ``val_fraction``)."""
    test = table["re"].isin([float(r) for r in spec.test_re])
    if spec.val_re:
        is_val = table["re"].isin([float(r) for r in spec.val_re]) & ~test
    else:
        train_polars = sorted({(a, r) for a, r in zip(table.loc[~test, "airfoil"], table.loc[~test, "re"])})
        val = choose_val_polars(train_polars, spec.val_fraction, seed)
        is_val = pd.Series([(a, r) in val for a, r in zip(table["airfoil"], table["re"])], index=table.index) & ~test
    return pd.Series(np.where(test, "test", np.where(is_val, "val", "train")), index=table.index)


# ----------------------------------------------------------------------------------------------------------------
# Prepare: raw -> processed


@dataclass
class PrepareResult:
    tables: dict[str, pd.DataFrame]  # all, train, val, test
    report: pd.DataFrame  # one row per polar: requested, converged, dropped per reason, outliers, kept, split

    @property
    def summary(self) -> dict[str, int]:
        out = {f"points_{name}": len(t) for name, t in self.tables.items()}
        for col in ["not_converged", *DROP_REASONS, "outlier"]:
            out[f"points_{col}"] = int(self.report[col].sum())
        out["polars"] = len(self.report)
        return out


def load_polar_table(job: xfoil.PolarJob) -> pd.DataFrame:
    """One raw polar as rows of the processed schema (before cleaning), checked against its job."""
    raw = parse_polar(job.out_path)
    _check_raw(job, raw, hint="regenerate the raw data with `aerorom-data dataset.overwrite=true`")
    camber, camber_pos, thickness = naca4_params(job.airfoil)
    return pd.DataFrame({
        "airfoil": job.airfoil, "camber": camber, "camber_pos": camber_pos, "thickness": thickness,
        "re": float(job.re), "ncrit": float(job.ncrit),
        "alpha_deg": raw["alpha"], "cl": raw["CL"], "cd": raw["CD"], "cdp": raw["CDp"], "cm": raw["CM"],
        "xtr_top": raw["Top_Xtr"], "xtr_bot": raw["Bot_Xtr"],
    })


def clean_all(spec: DatasetConfig, raw_dir: str | os.PathLike, seed: int) -> PrepareResult:
    """Parse, clean, flag and split every polar of ``spec`` (no files written)."""
    frames, rows = [], []
    todo = jobs(spec, raw_dir)
    missing = [job for job in todo if not job.out_path.exists()]
    if len(missing) > spec.max_failed_polars:
        names = ", ".join(j.out_path.name for j in missing[:5]) + (" ..." if len(missing) > 5 else "")
        raise FileNotFoundError(f"{len(missing)} raw polar(s) missing in {Path(raw_dir)} ({names}), more than "
                                f"dataset.max_failed_polars={spec.max_failed_polars}; run `aerorom-data` for "
                                f"dataset '{spec.name}' first")
    for job in todo:
        if job in missing:
            rows.append({"airfoil": job.airfoil, "re": float(job.re), "ncrit": float(job.ncrit), "file": "",
                         "requested": len(job.alphas), "parsed": 0, "not_converged": len(job.alphas),
                         **dict.fromkeys(DROP_REASONS, 0), "outlier": 0, "kept": 0, "outlier_alphas": ""})
            continue
        raw = load_polar_table(job)
        kept, dropped = clean_polar(raw)
        kept["outlier"] = flag_outliers(kept, spec)
        frames.append(kept)
        converged = raw["alpha_deg"].dropna().round(6).unique()
        rows.append({"airfoil": job.airfoil, "re": float(job.re), "ncrit": float(job.ncrit),
                     "file": job.out_path.name, "requested": len(job.alphas), "parsed": len(raw),
                     "not_converged": int(sum(1 for a in job.alphas if np.min(np.abs(converged - a), initial=1.0) > 1e-3)),
                     **dropped, "outlier": int(kept["outlier"].sum()),
                     "kept": int((~kept["outlier"]).sum()),
                     "outlier_alphas": " ".join(f"{a:g}" for a in kept.loc[kept["outlier"], "alpha_deg"])})
    if not any(len(f) for f in frames):
        raise ValueError(f"no converged point in any polar of dataset '{spec.name}' under {Path(raw_dir)}")
    table = pd.concat([f for f in frames if len(f)], ignore_index=True)
    table["outlier"] = table["outlier"].astype(bool)
    table["split"] = assign_splits(table, spec, seed)
    table = table[COLUMNS]
    report = pd.DataFrame(rows)
    split_of = table.groupby(["airfoil", "re"])["split"].first().to_dict()
    report.insert(3, "split", [split_of.get((a, r), "missing") for a, r in zip(report["airfoil"], report["re"])])
    usable = table[~table["outlier"]]
    tables = {"all": table, **{s: usable[usable["split"] == s].reset_index(drop=True) for s in ("train", "val", "test")}}
    return PrepareResult(tables=tables, report=report)


def prepare(spec: DatasetConfig, raw_dir: str | os.PathLike, processed_dir: str | os.PathLike, seed: int) -> PrepareResult:
    """Raw polars -> ``processed_dir/{all,train,val,test}.csv`` and ``cleaning_report.csv`` (each written atomically)."""
    result = clean_all(spec, raw_dir, seed)
    processed_dir = Path(processed_dir)
    for name, table in result.tables.items():
        write_csv(processed_dir / f"{name}.csv", table)
    write_csv(processed_dir / "cleaning_report.csv", result.report)
    return result


# ----------------------------------------------------------------------------------------------------------------
# Plot


def plot_polars(table: pd.DataFrame, max_airfoils: int = 6):
    """cl(alpha) and cd(alpha) per airfoil, one line per Re, split shown by line style, outliers as red crosses.

    Built on a bare matplotlib ``Figure`` (Agg, no pyplot state); the first ``max_airfoils`` airfoils are shown.
    """
    from matplotlib.figure import Figure

    names = list(dict.fromkeys(table["airfoil"]))[:max_airfoils]
    fig = Figure(figsize=(3.2 * len(names), 6.0))
    axes = np.atleast_2d(fig.subplots(2, len(names), sharex=True, squeeze=False))
    styles = {"train": "-", "val": "--", "test": ":"}
    res = sorted(table["re"].unique())
    colours = {r: f"C{i % 10}" for i, r in enumerate(res)}
    for col, name in enumerate(names):
        sub = table[table["airfoil"] == name]
        for r, polar in sub.groupby("re"):
            split = polar["split"].iloc[0]
            for row, key in enumerate(("cl", "cd")):
                ax = axes[row, col]
                ax.plot(polar["alpha_deg"], polar[key], styles.get(split, "-"), color=colours[r], lw=1.2,
                        label=f"Re {r:.3g} ({split})")
                bad = polar[polar["outlier"]]
                ax.plot(bad["alpha_deg"], bad[key], "x", color="red", ms=7)
        axes[0, col].set_title(name)
        axes[1, col].set_xlabel("alpha [deg]")
        axes[1, col].set_yscale("log")
    axes[0, 0].set_ylabel("cl")
    axes[1, 0].set_ylabel("cd (log)")
    axes[0, 0].legend(fontsize=7)
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
    fig.suptitle("XFOIL polars (red x: smoothness outliers, excluded from splits)")
    return fig
