"""2D section aerodynamics behind one interface, so the controller can decide with any model and the plant always
uses the XFOIL "truth".

Every model has ``coefficients(alpha_deg, shape, re) -> (cl, cd)`` (vectorised; queries outside the model's
``envelope`` are clipped into it), ``in_envelope(...)`` (the caller counts what it had to clip) and ``envelope``
(dict of (min, max) for alpha_deg, the shape and re). The shape is the section's second input: the camber of a NACA
family [chord fraction] or the flap deflection of one flapped section [deg] (``flap_deg``); the envelope's keys say
which (:func:`shape_input`), and the plant and the decider of a lap must agree (:func:`check_same_shape`).
"""

from __future__ import annotations

import bisect
import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.interpolate import CubicSpline, PchipInterpolator

from aerorom.config import require
from aerorom.data.tables import COEFFICIENT_COLUMNS, query_columns, read_table, usable_rows
from aerorom.rom import query
from aerorom.rom.baseline import PhysicsBaseline
from aerorom.rom.ensemble import MANIFEST_FILE, is_ensemble, load_model
from aerorom.rom.pirom import META_FILE

#: The columns every XFOIL table needs besides its shape column (``tables.query_columns``: camber or flap_deg).
TABLE_COLUMNS = ("re", "alpha_deg", *COEFFICIENT_COLUMNS)


def shape_input(model) -> str:
    """The shape input of a section model (anything with an ``envelope``): ``camber`` or ``flap_deg``."""
    return query.input_names(model.envelope)[1]


def check_same_shape(plant, decider) -> str:
    """The wing's shape input, which the plant and the decider must share (a ValueError in one line otherwise: a
    camber model cannot decide for a flapped wing, nor the reverse)."""
    plant_shape, decider_shape = shape_input(plant), shape_input(decider)
    if plant_shape != decider_shape:
        raise ValueError(
            f"the plant ({plant.name}) sets the wing by {plant_shape} but the decider ({decider.name}) by "
            f"{decider_shape}: aero.table_csv and the decider must be the same section (wing=s1223 sets both)"
        )
    return plant_shape


@dataclass
class AeroConfig:
    """Schema of the `aero` config group: the model the controller decides with (the plant always uses the table)."""

    kind: str = "rom"
    table_csv: str = "data/processed/wing/all.csv"  # XFOIL dataset: the plant's truth (and the physics fit)
    model_dir: str | None = None  # aero=rom: folder written by aerorom-train; default models_dir/model.name
    # a flapped section's flap hinge [x/c] (its dataset's coordinate_section.hinge_x): aero=physics needs it for the
    # baseline's thin-airfoil flap theory; a NACA table leaves it null
    hinge_x: float | None = None

    def __post_init__(self):
        require(self.kind in AERO_BUILDERS, f"aero.kind must be one of {'|'.join(AERO_BUILDERS)}, got {self.kind!r}")
        require(
            self.hinge_x is None or 0.0 < self.hinge_x < 1.0,
            f"aero.hinge_x must lie inside the chord, in (0, 1), got {self.hinge_x}",
        )


class AeroModel:
    """Shared envelope handling; subclasses implement ``_predict`` on in-envelope arrays."""

    name = "aero"
    envelope: dict[str, tuple[float, float]]

    def _checked(self, alpha_deg, shape, re) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        names = query.input_names(self.envelope)  # a non-finite value is named by this model's own input
        return query.check_query(alpha_deg, shape, re, plausible=False, names=names)

    def clip(self, alpha_deg, shape, re) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The queries moved into the envelope (non-finite ones are refused)."""
        return query.clip(self.envelope, *self._checked(alpha_deg, shape, re))

    def in_envelope(self, alpha_deg, shape, re) -> np.ndarray:
        return query.inside(self.envelope, *self._checked(alpha_deg, shape, re))

    def coefficients(self, alpha_deg, shape, re):
        """Section (cl, cd) at alpha [deg], the shape (camber, or flap [deg]) and Re; out-of-envelope queries are
        answered at the nearest envelope point."""
        return self._predict(*self.clip(alpha_deg, shape, re))

    def coefficients_grid(self, alphas: np.ndarray, shapes: np.ndarray, re: float):
        """(cl, cd) of shape (len(alphas), len(shapes)) at one Reynolds number: the controller's feasible set."""
        a, c = np.meshgrid(alphas, shapes, indexing="ij")
        return self.coefficients(a, c, np.full(a.shape, re))

    def point(self, alpha_deg: float, shape: float, re: float) -> tuple[float, float]:
        """One query on floats (clipped into the envelope); the ODE right-hand side's path."""
        cl, cd = self.coefficients(alpha_deg, shape, re)
        return float(cl), float(cd)

    def _predict(self, a, c, r):  # pragma: no cover - interface
        raise NotImplementedError


class _CardinalWeights:
    """Natural cubic spline of the identity: evaluated at x it gives every node's interpolation weight.

    Evaluated by hand from the spline's piecewise coefficients (a few array ops), because the control loop and the
    ODE ask for one point at a time and scipy's generic call costs ~100 us.
    """

    def __init__(self, nodes: np.ndarray):
        spline = CubicSpline(nodes, np.eye(len(nodes)), bc_type="natural")
        self.breaks = np.asarray(spline.x)
        self.coef = np.asarray(spline.c)  # (4, n-1, n): cubic coefficients of every cardinal function per interval
        self.breaks_list = self.breaks.tolist()
        self.coef_by_interval = [
            tuple(np.ascontiguousarray(self.coef[k, i]) for k in range(4)) for i in range(len(nodes) - 1)
        ]

    def at(self, x: float) -> np.ndarray:
        """Weights at one float x (no array conversion overhead)."""
        i = min(max(bisect.bisect_right(self.breaks_list, x) - 1, 0), len(self.breaks_list) - 2)
        dx = x - self.breaks_list[i]
        c0, c1, c2, c3 = self.coef_by_interval[i]
        return ((c0 * dx + c1) * dx + c2) * dx + c3

    def __call__(self, x: np.ndarray) -> np.ndarray:
        i = np.clip(np.searchsorted(self.breaks, x, side="right") - 1, 0, len(self.breaks) - 2)
        dx = (x - self.breaks[i])[:, None]
        c = self.coef[:, i, :]
        return ((c[0] * dx + c[1]) * dx + c[2]) * dx + c[3]


def _is_sparse(n_present: int, n_nodes: int) -> bool:
    return n_present < 4 or n_present < 0.5 * n_nodes


def _fill_line(alpha_nodes: np.ndarray, alpha: np.ndarray, values: np.ndarray, where: str) -> np.ndarray:
    """Values on all alpha nodes from the converged ones: PCHIP inside, linear from the two nearest at the ends."""
    order = np.argsort(alpha)
    alpha, values = alpha[order], values[order]
    if _is_sparse(len(alpha), len(alpha_nodes)):
        raise ValueError(
            f"XFOIL table: only {len(alpha)} of {len(alpha_nodes)} angles present for {where}; too few to fill the gaps"
        )
    out = PchipInterpolator(alpha, values, extrapolate=False)(alpha_nodes)
    lo, hi = alpha_nodes < alpha[0], alpha_nodes > alpha[-1]
    out[lo] = values[0] + (alpha_nodes[lo] - alpha[0]) * (values[1] - values[0]) / (alpha[1] - alpha[0])
    out[hi] = values[-1] + (alpha_nodes[hi] - alpha[-1]) * (values[-1] - values[-2]) / (alpha[-1] - alpha[-2])
    return out


def _fill_from_neighbours(grid, i, j, log_re, alpha_nodes, line: pd.DataFrame, where: str) -> np.ndarray:
    """A (shape, Re) line with too few converged angles (XFOIL failed on most of it): its neighbours in log Re at
    the same shape, interpolated (nearest one at the table's ends), corrected by the line's own points (the
    difference to the neighbours, interpolated linearly in alpha and held beyond them), which it keeps exactly.
    ``where`` names the shape (``camber=0.02``) in the error."""
    full = [jj for jj in range(grid.shape[2]) if jj != j and np.isfinite(grid[0, i, jj]).all()]
    below, above = [jj for jj in full if jj < j], [jj for jj in full if jj > j]
    if not below and not above:
        raise ValueError(f"XFOIL table: {where} has no Reynolds number with enough converged angles")
    if below and above:
        lo, hi = below[-1], above[0]
        w = (log_re[j] - log_re[lo]) / (log_re[hi] - log_re[lo])
        guess = (1.0 - w) * grid[:, i, lo] + w * grid[:, i, hi]
    else:
        guess = grid[:, i, (below or above)[-1 if below else 0]].copy()
    out = guess.copy()
    if len(line):
        a = line["alpha_deg"].round(6).to_numpy()
        order = np.argsort(a)
        a = a[order]
        for k, col in enumerate(("cl", "cd")):
            own = line[col].to_numpy()[order]
            offset = own - np.interp(a, alpha_nodes, guess[k])
            out[k] = guess[k] + np.interp(alpha_nodes, a, offset)
            idx = np.searchsorted(alpha_nodes, a)
            out[k, idx] = own
    return out


class XfoilTableAero(AeroModel):
    """Smooth interpolation of the XFOIL dataset over (alpha, shape, log Re): the plant's truth.

    The shape is the table's (``tables.query_columns``): the camber of a NACA family, or the flap deflection [deg]
    of a flapped section. Natural cubic splines in each of the three directions (tensor product), so forces vary
    smoothly with the wing setting and the speed, through every XFOIL point at the nodes. Missing XFOIL points
    (non-converged or flagged outliers) are filled along alpha first.
    """

    name = "xfoil_table"

    def __init__(self):
        self.alpha_nodes_ = None

    def fit(self, frame: pd.DataFrame) -> XfoilTableAero:
        """Fit the splines to a processed table's rows (outliers flagged in ``outlier`` are left out and filled);
        the shape input is the table's (``flap_deg`` if it has that column, else ``camber``)."""
        _, shape, _ = query_columns(frame)
        columns = [shape, *TABLE_COLUMNS]
        missing = [c for c in columns if c not in frame.columns]
        if missing:
            raise ValueError(f"XFOIL table is missing columns {missing}; expected {columns}")
        df = usable_rows(frame)
        if "ncrit" in df.columns and df["ncrit"].nunique() > 1:
            raise ValueError(
                f"XFOIL table mixes Ncrit values {sorted(df['ncrit'].unique())}; give one transition setting"
            )
        df = df[np.isfinite(df[columns]).all(axis=1)]
        shapes = np.sort(df[shape].unique())
        res = np.sort(df["re"].unique())
        alphas = np.sort(df["alpha_deg"].round(6).unique())
        if len(shapes) < 2 or len(res) < 2 or len(alphas) < 4:
            raise ValueError(
                f"XFOIL table needs >= 2 values of {shape}, >= 2 Re and >= 4 angles; "
                f"got {len(shapes)}, {len(res)}, {len(alphas)}"
            )
        grid = np.full((2, len(shapes), len(res), len(alphas)), np.nan)
        sparse = []  # (shape, Re) lines with too few converged angles: filled from their Re neighbours below
        for i, c in enumerate(shapes):
            for j, r in enumerate(res):
                line = df[(df[shape] == c) & (df["re"] == r)]
                where = f"{shape}={c:g}, Re={r:.3g}"
                if _is_sparse(len(line), len(alphas)) and len(res) > 2:
                    sparse.append((i, j, line))
                    continue
                for k, col in enumerate(("cl", "cd")):
                    grid[k, i, j] = _fill_line(alphas, line["alpha_deg"].to_numpy(), line[col].to_numpy(), where)
        for i, j, line in sparse:
            grid[:, i, j] = _fill_from_neighbours(grid, i, j, np.log(res), alphas, line, f"{shape}={shapes[i]:g}")
        self.n_lines_from_neighbours_ = len(sparse)
        self.shapes_, self.res_, self.alpha_nodes_ = shapes, res, alphas
        self._flat_grid = grid.reshape(-1, len(alphas))
        self._flat_grid_t = np.ascontiguousarray(self._flat_grid.T)
        self._grid_re_last = np.ascontiguousarray(grid.transpose(0, 1, 3, 2))
        self.n_filled_ = int(len(shapes) * len(res) * len(alphas) - len(df.drop_duplicates([shape, "re", "alpha_deg"])))
        self._wc, self._wr, self._wa = (_CardinalWeights(nodes) for nodes in (shapes, np.log(res), alphas))
        self.envelope = {
            "alpha_deg": (float(alphas[0]), float(alphas[-1])),
            shape: (float(shapes[0]), float(shapes[-1])),
            "re": (float(res[0]), float(res[-1])),
        }
        self._shape = shape
        return self

    @classmethod
    def from_csv(cls, path: str | Path) -> XfoilTableAero:
        """The table of a processed CSV (``all.csv`` of a dataset, outliers flagged), NACA or flapped."""
        return cls().fit(read_table(path, drop_outliers=False, required=TABLE_COLUMNS))

    def _predict(self, a, c, r):
        if self.alpha_nodes_ is None:
            raise RuntimeError("XfoilTableAero is not fitted; call fit() or from_csv()")
        shape = a.shape
        wa, wc, wr = self._wa(a.ravel()), self._wc(c.ravel()), self._wr(np.log(r.ravel()))
        # (n, 41) @ (41, 2*nc*nr): contiguous on both sides (a transposed operand is ~40x slower in OpenBLAS here)
        along_alpha = (wa @ self._flat_grid_t).reshape(-1, 2, len(self.shapes_), len(self.res_))
        # Re, then the shape, per query: two contractions without the (n, 2, cambers, Re) temporaries of a broadcast
        # product (7x faster; the same sums in another order, equal within a few ulps)
        out = np.einsum("nkc,nc->nk", np.einsum("nkcr,nr->nkc", along_alpha, wr), wc)
        return out[:, 0].reshape(shape), np.maximum(out[:, 1], 1e-5).reshape(shape)

    def coefficients_grid(self, alphas: np.ndarray, shapes: np.ndarray, re: float):
        """Tensor-product grid in one contraction (the weights of each axis are computed once)."""
        e = self.envelope
        wa = self._wa(np.clip(np.asarray(alphas, dtype=float), *e["alpha_deg"]))
        wc = self._wc(np.clip(np.asarray(shapes, dtype=float), *e[self._shape]))
        wr = self._wr.at(math.log(min(max(float(re), e["re"][0]), e["re"][1])))
        per_re = self._grid_re_last @ wr  # (k, c, a)
        out = np.einsum("kca,ia,jc->kij", per_re, wa, wc)
        return out[0], np.maximum(out[1], 1e-5)

    def point(self, alpha_deg: float, shape: float, re: float) -> tuple[float, float]:
        if not (math.isfinite(alpha_deg) and math.isfinite(shape) and math.isfinite(re)):
            raise ValueError(f"aero query: non-finite input alpha_deg={alpha_deg}, {self._shape}={shape}, re={re}")
        e = self.envelope
        a = min(max(alpha_deg, e["alpha_deg"][0]), e["alpha_deg"][1])
        c = min(max(shape, e[self._shape][0]), e[self._shape][1])
        r = min(max(re, e["re"][0]), e["re"][1])
        wa, wc, wr = self._wa.at(a), self._wc.at(c), self._wr.at(math.log(r))
        cl, cd = (self._flat_grid @ wa).reshape(2, len(self.shapes_), len(self.res_)) @ wr @ wc
        return float(cl), max(float(cd), 1e-5)


class PhysicsAero(AeroModel):
    """Physics only: the ROM workstream's thin-airfoil lift + drag-polar baseline, fitted to the XFOIL table."""

    name = "physics"

    def __init__(self, baseline: PhysicsBaseline, envelope: dict[str, tuple[float, float]]):
        self.baseline = baseline
        self.envelope = dict(envelope)

    @classmethod
    def fit(cls, frame: pd.DataFrame, hinge_x: float | None = None) -> PhysicsAero:
        """The baseline fitted to a processed table's rows; a flapped section's table (a ``flap_deg`` column)
        needs its flap's ``hinge_x`` [x/c] (thin-airfoil flap theory), a NACA family's none."""
        df = usable_rows(frame)
        _, shape, _ = query_columns(df)
        if (shape == "flap_deg") != (hinge_x is not None):
            raise ValueError(
                "aero=physics on a flapped section's table needs aero.hinge_x (its flap hinge, x/c)"
                if hinge_x is None
                else "aero.hinge_x is only for a flapped section's table (one with a flap_deg column)"
            )
        base = PhysicsBaseline(hinge_x=hinge_x).fit(df["alpha_deg"], df[shape], df["re"], df["cl"], df["cd"])
        return cls(base, query.envelope_of(df))

    def _predict(self, a, c, r):
        cl, cd = self.baseline.predict(a, c, r)
        return cl, np.maximum(cd, 1e-5)


class RomAero(AeroModel):
    """The trained PI-ROM (``aerorom.rom.PIROM``): the model the active controller is meant to decide with."""

    name = "rom"

    def __init__(self, rom):
        self.rom = rom
        self.envelope = {k: (float(v[0]), float(v[1])) for k, v in rom.envelope.items()}

    @classmethod
    def load(cls, model_dir: str | Path) -> RomAero:
        """A folder holding one PI-ROM (meta.json + weights.npz) or a seed ensemble of them (ensemble.json)."""
        model_dir = Path(model_dir)
        if not model_dir.is_dir():
            raise FileNotFoundError(f"ROM model folder {model_dir} not found: train it first (aerorom-train)")
        if not (is_ensemble(model_dir) or (model_dir / META_FILE).is_file()):
            raise FileNotFoundError(
                f"ROM model folder {model_dir} holds neither a PI-ROM (meta.json) nor an ensemble ({MANIFEST_FILE})"
            )
        return cls(load_model(model_dir))

    def in_envelope(self, alpha_deg, shape, re) -> np.ndarray:
        return np.asarray(self.rom.in_envelope(alpha_deg, shape, re), dtype=bool)

    def point(self, alpha_deg: float, shape: float, re: float) -> tuple[float, float]:
        """One query on floats, clipped into the envelope, through the ROM's float path (about a third of the array
        path's cost: the curvature controller asks one such point per decision). NaN passes the clip and is refused
        by the ROM, naming the input."""
        (a0, a1), (c0, c1), (r0, r1) = (self.envelope[k] for k in query.input_names(self.envelope))
        clipped = min(max(float(alpha_deg), a0), a1), min(max(float(shape), c0), c1), min(max(float(re), r0), r1)
        cl, cd = self.rom.predict(*clipped)
        return float(cl), max(float(cd), 1e-5)

    def _predict(self, a, c, r):
        cl, cd = self.rom.predict_inside(a, c, r)  # checked and clipped by coefficients(): not checked again
        return np.asarray(cl, dtype=float), np.maximum(np.asarray(cd, dtype=float), 1e-5)


def build_plant_aero(cfg: AeroConfig) -> XfoilTableAero:
    """The truth model the car's forces come from, whatever the controller uses: the XFOIL table ``cfg.table_csv``
    (alpha [deg], the shape: camber [chord fraction] or flap [deg], Re) fitted once per process and file version (a
    Hydra multirun's laps share it; nothing mutates a fitted table)."""
    path = Path(cfg.table_csv)
    try:
        stat = path.resolve().stat()
    except OSError:  # missing: from_csv names the file
        return XfoilTableAero.from_csv(path)
    return _fitted_table(str(path.resolve()), stat.st_mtime_ns, stat.st_size)


@functools.lru_cache(maxsize=4)
def _fitted_table(path: str, mtime_ns: int, size: int) -> XfoilTableAero:
    """build_plant_aero's table, keyed by the file's version (a rewritten file is fitted again)."""
    return XfoilTableAero.from_csv(path)


def _rom_decider(cfg: AeroConfig, models_dir, model_name, plant) -> AeroModel:
    folder = cfg.model_dir or (Path(models_dir) / model_name if models_dir and model_name else None)
    if folder is None:
        raise ValueError("aero=rom needs aero.model_dir or paths.models_dir + model.name")
    return RomAero.load(folder)


#: The one registry of what a controller can decide with: ``aero.kind`` -> builder(cfg, models_dir, model, plant).
AERO_BUILDERS: dict[str, Callable[..., AeroModel]] = {
    "rom": _rom_decider,
    "xfoil_table": lambda cfg, models_dir, model_name, plant: plant if plant is not None else build_plant_aero(cfg),
    "physics": lambda cfg, models_dir, model_name, plant: PhysicsAero.fit(
        read_table(cfg.table_csv, drop_outliers=False, required=TABLE_COLUMNS), cfg.hinge_x
    ),
}


def build_aero(
    cfg: AeroConfig,
    models_dir: str | Path | None = None,
    model_name: str | None = None,
    plant: XfoilTableAero | None = None,
) -> AeroModel:
    """The controller's aero model from the `aero` config (rom reads models_dir/model_name unless aero.model_dir)."""
    return AERO_BUILDERS[cfg.kind](cfg, models_dir, model_name, plant)
