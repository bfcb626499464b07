"""Evaluation of a PI-ROM on unseen data: metrics, breakdown tables, plots and the speed benchmark vs XFOIL.

Plots use matplotlib's object API (``Figure``, rendered by Agg) so nothing depends on a display or pyplot state.
"""

from __future__ import annotations

import timeit
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from sklearn.metrics import mean_absolute_error, r2_score

from aerorom.config import require
from aerorom.rom import PIROM
from aerorom.rom.metrics import coefficient_metrics, range_nmape

# The speed case: NACA 2412, Re 1e6, alpha 5 deg.
SPEED_CASE = {"airfoil": "NACA2412", "camber": 0.02, "re": 1e6, "alpha_deg": 5.0}
# The targets on the paper test split: metric -> (bound, "max" | "min").
TARGETS = {"test_cl_mae": (0.003, "max"), "test_cd_mae": (0.00018, "max"), "test_cl_r2": (0.999, "min"),
           "test_cd_r2": (0.997, "min"), "grid_cd_nonpositive": (0.0, "max"), "rom_query_us": (10.0, "max"),
           "speedup_vs_xfoil": (1000.0, "min")}
# The source study's published figures (iteration 2), for the comparison table.
PAPER = {"test_cl_mae": 0.0298, "test_cd_mae": 0.0034, "test_cd_r2": 0.7467, "test_cl_r2": 0.9959,
         "speedup_vs_xfoil": 26.58}


@dataclass
class EvaluateConfig:
    """Schema of the ``evaluate`` config node (speed benchmark sizes, NeuralFoil comparison)."""

    n_single: int = 20000  # timed single queries per repeat
    n_batch: int = 100000  # size of the timed batch
    repeats: int = 5  # timeit repeats (best is reported, median too)
    xfoil_repeats: int = 3  # XFOIL runs per timing (median)
    neuralfoil: bool = True  # compare with NeuralFoil if installed (the `neuralfoil` extra)

    def __post_init__(self):
        for key in ("n_single", "n_batch", "repeats", "xfoil_repeats"):
            require(getattr(self, key) >= 1, f"evaluate.{key} must be >= 1, got {getattr(self, key)}")


def target_table(metrics: dict[str, float]) -> pd.DataFrame:
    """Each issue target with the measured value, the paper's figure and whether it holds."""
    rows = []
    for key, (bound, kind) in TARGETS.items():
        value = metrics.get(key, float("nan"))
        met = bool(value <= bound) if kind == "max" else bool(value >= bound)
        rows.append({"metric": key, "value": value, "target": f"{'<=' if kind == 'max' else '>='} {bound:g}",
                     "met": met and np.isfinite(value), "paper": PAPER.get(key, float("nan"))})
    return pd.DataFrame(rows)


# ------------------------------------------------------------------------------------------------------- accuracy
def predictions(rom: PIROM, df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with ``cl_pred``, ``cd_pred``, signed errors and the envelope flag."""
    a, c, r = (df[k].to_numpy(float) for k in ("alpha_deg", "camber", "re"))
    cl, cd = rom.predict(a, c, r)
    out = df.copy()
    out["cl_pred"], out["cd_pred"] = cl, cd
    out["cl_err"], out["cd_err"] = cl - out["cl"], cd - out["cd"]
    out["in_envelope"] = rom.in_envelope(a, c, r)
    return out


def evaluate(rom: PIROM, test_df: pd.DataFrame, prefix: str = "test") -> dict[str, float]:
    """MAE, range-normalised MAPE, R^2 (scikit-learn) for CL and CD, plus the out-of-envelope fraction."""
    table = predictions(rom, test_df)
    metrics = table_metrics(table, prefix)
    metrics[f"{prefix}_out_of_envelope_frac"] = float(1.0 - table["in_envelope"].mean())
    return metrics


def table_metrics(table: pd.DataFrame, prefix: str) -> dict[str, float]:
    """Metrics of a table with ``cl, cd, cl_pred, cd_pred`` columns (ROM or NeuralFoil predictions)."""
    return coefficient_metrics(table["cl"], table["cd"], table["cl_pred"], table["cd_pred"], prefix)


def breakdown(table: pd.DataFrame, by: str) -> pd.DataFrame:
    """Per-group accuracy of a ``predictions`` table (e.g. ``by="airfoil"`` or ``by="re"``)."""
    rows = []
    for key, g in table.groupby(by, sort=True):
        row = {by: key, "n": len(g)}
        for name in ("cl", "cd"):
            row[f"{name}_mae"] = mean_absolute_error(g[name], g[f"{name}_pred"])
            row[f"{name}_nmape"] = range_nmape(g[name], g[f"{name}_pred"])
            row[f"{name}_r2"] = r2_score(g[name], g[f"{name}_pred"]) if len(g) > 1 else float("nan")
            row[f"{name}_max_abs"] = float(np.abs(g[f"{name}_err"]).max())
        rows.append(row)
    return pd.DataFrame(rows)


def drag_positivity(rom: PIROM, n_alpha: int = 81, n_camber: int = 21, n_re: int = 21) -> dict[str, float]:
    """Minimum predicted CD and count of CD <= 0 on a dense (alpha, camber, Re) grid over the envelope."""
    env = rom.envelope
    a = np.linspace(*env["alpha_deg"], n_alpha)
    c = np.linspace(*env["camber"], n_camber)
    r = np.geomspace(*env["re"], n_re)
    aa, cc, rr = np.meshgrid(a, c, r, indexing="ij")
    _, cd = rom.predict(aa, cc, rr)
    return {"grid_points": float(cd.size), "grid_cd_min": float(cd.min()),
            "grid_cd_nonpositive": float((cd <= 0).sum())}


# ------------------------------------------------------------------------------------------------------- NeuralFoil
def neuralfoil_available() -> bool:
    try:
        import aerosandbox  # noqa: F401
        import neuralfoil  # noqa: F401
    except ImportError:
        return False
    return True


def _kulfan_parameters(airfoil: str) -> dict:
    import aerosandbox as asb

    return asb.Airfoil(airfoil.lower()).to_kulfan_airfoil().kulfan_parameters


def neuralfoil_predictions(df: pd.DataFrame, model_size: str = "xlarge") -> pd.DataFrame:
    """NeuralFoil CL/CD for every row (by airfoil name, Ncrit 9): the public surrogate to compare against."""
    import neuralfoil as nf

    out = df.copy()
    out["cl_pred"], out["cd_pred"] = np.nan, np.nan
    for airfoil, g in df.groupby("airfoil"):
        res = nf.get_aero_from_kulfan_parameters(_kulfan_parameters(airfoil), alpha=g["alpha_deg"].to_numpy(float),
                                                 Re=g["re"].to_numpy(float), n_crit=9.0, model_size=model_size)
        out.loc[g.index, "cl_pred"] = np.asarray(res["CL"], dtype=float).ravel()
        out.loc[g.index, "cd_pred"] = np.asarray(res["CD"], dtype=float).ravel()
    out["cl_err"], out["cd_err"] = out["cl_pred"] - out["cl"], out["cd_pred"] - out["cd"]
    return out


def neuralfoil_metrics(df: pd.DataFrame, prefix: str = "neuralfoil", model_size: str = "xlarge") -> dict[str, float]:
    return table_metrics(neuralfoil_predictions(df, model_size), prefix)


# ------------------------------------------------------------------------------------------------------- speed
def _per_call_seconds(fn, number: int, repeats: int) -> tuple[float, float]:
    """(best, median) seconds per call over ``repeats`` timeit runs: best is the code's cost, median its noise."""
    runs = sorted(t / number for t in timeit.repeat(fn, number=number, repeat=repeats))
    return runs[0], runs[len(runs) // 2]


def speed_benchmark(rom: PIROM, n_single: int = 20000, n_batch: int = 100000, repeats: int = 5,
                    xfoil_repeats: int = 3, sweep_alphas: Sequence[float] = tuple(np.arange(-5.0, 15.5, 0.5)),
                    neuralfoil: bool = True, case: dict | None = None) -> dict[str, float]:
    """ROM single-query latency and batched throughput vs XFOIL (cold process and per point in a sweep).

    Same case for all (default NACA 2412, Re 1e6, alpha 5 deg). Speedups are XFOIL time / ROM time.
    """
    from aerorom import xfoil  # the data workstream's runner of the real binary

    case = dict(SPEED_CASE if case is None else case)
    a, c, r = float(case["alpha_deg"]), float(case["camber"]), float(case["re"])
    rom.predict(a, c, r)  # warm-up
    single, single_median = _per_call_seconds(lambda: rom.predict(a, c, r), n_single, repeats)
    rng = np.random.default_rng(0)
    env = rom.envelope
    ab, cb = rng.uniform(*env["alpha_deg"], n_batch), rng.uniform(*env["camber"], n_batch)
    rb = np.exp(rng.uniform(*np.log(env["re"]), n_batch))
    batch, _ = _per_call_seconds(lambda: rom.predict(ab, cb, rb), 1, repeats)
    out = {"rom_query_us": single * 1e6, "rom_query_us_median": single_median * 1e6,
           "rom_batch_us_per_query": batch / n_batch * 1e6, "rom_batch_size": float(n_batch)}
    cold = xfoil.time_single_point(case["airfoil"], r, a, repeats=xfoil_repeats)
    sweep = xfoil.time_sweep_per_point(case["airfoil"], r, list(sweep_alphas), repeats=xfoil_repeats)
    out.update({"xfoil_query_ms": cold * 1e3, "xfoil_sweep_point_ms": sweep * 1e3,
                "speedup_vs_xfoil": cold / single, "speedup_vs_xfoil_sweep": sweep / single,
                "speedup_batch_vs_xfoil_sweep": sweep / (batch / n_batch)})
    if neuralfoil and neuralfoil_available():
        import neuralfoil as nf

        kulfan = _kulfan_parameters(case["airfoil"])
        nf_single, _ = _per_call_seconds(
            lambda: nf.get_aero_from_kulfan_parameters(kulfan, alpha=a, Re=r, model_size="xlarge"), 200, repeats)
        nb = min(n_batch, 10000)
        nf_batch, _ = _per_call_seconds(
            lambda: nf.get_aero_from_kulfan_parameters(kulfan, alpha=ab[:nb], Re=rb[:nb], model_size="xlarge"),
            1, repeats)
        out.update({"neuralfoil_query_us": nf_single * 1e6, "neuralfoil_batch_us_per_query": nf_batch / nb * 1e6})
    return out


# ------------------------------------------------------------------------------------------------------- plots
def _grid(n: int, width: float = 4.2, height: float = 3.4) -> tuple[Figure, list]:
    cols = min(n, 4)
    rows = int(np.ceil(n / cols))
    fig = Figure(figsize=(width * cols, height * rows), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False).ravel().tolist()
    for ax in axes[n:]:
        ax.set_visible(False)
    return fig, axes[:n]


def plot_parity(table: pd.DataFrame, title: str = "") -> Figure:
    fig, (ax_cl, ax_cd) = _grid(2, 4.6, 4.2)
    for ax, name in ((ax_cl, "cl"), (ax_cd, "cd")):
        for airfoil, g in table.groupby("airfoil"):
            ax.scatter(g[name], g[f"{name}_pred"], s=10, label=airfoil)
        lo, hi = table[[name, f"{name}_pred"]].min().min(), table[[name, f"{name}_pred"]].max().max()
        ax.plot([lo, hi], [lo, hi], "k--", lw=1, label="ideal")
        ax.set_xlabel(f"XFOIL {name.upper()}")
        ax.set_ylabel(f"predicted {name.upper()}")
        mae, r2 = mean_absolute_error(table[name], table[f"{name}_pred"]), r2_score(table[name], table[f"{name}_pred"])
        ax.set_title(f"{name.upper()}: MAE {mae:.4g}, R² {r2:.4f}")
        ax.grid(alpha=0.3)
    ax_cl.legend(fontsize=8)
    fig.suptitle(title)
    return fig


def plot_polars(table: pd.DataFrame, title: str = "") -> Figure:
    """Per airfoil: CL vs alpha (top) and CD vs CL (bottom), predicted lines against XFOIL points."""
    groups = list(table.groupby("airfoil"))
    fig = Figure(figsize=(4.2 * len(groups), 7.0), layout="constrained")
    axes = fig.subplots(2, len(groups), squeeze=False)
    for j, (airfoil, g) in enumerate(groups):
        for re, h in g.groupby("re"):
            h = h.sort_values("alpha_deg")
            line = axes[0, j].plot(h["alpha_deg"], h["cl_pred"], "-", lw=1.5, label=f"ROM Re {re:.2g}")[0]
            axes[0, j].plot(h["alpha_deg"], h["cl"], "o", ms=3, color=line.get_color(), label=f"XFOIL Re {re:.2g}")
            axes[1, j].plot(h["cl_pred"], h["cd_pred"], "-", lw=1.5, color=line.get_color())
            axes[1, j].plot(h["cl"], h["cd"], "o", ms=3, color=line.get_color())
        axes[0, j].set_title(airfoil)
        axes[0, j].set_xlabel("alpha [deg]")
        axes[0, j].set_ylabel("CL")
        axes[1, j].set_xlabel("CL")
        axes[1, j].set_ylabel("CD")
        for ax in axes[:, j]:
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(title or "lines: ROM, points: XFOIL")
    return fig


def plot_error_heatmaps(table: pd.DataFrame, title: str = "") -> Figure:
    """|error| over (alpha, camber) for CL and CD (mean over Re)."""
    fig, axes = _grid(2, 5.0, 4.0)
    for ax, name in zip(axes, ("cl", "cd")):
        grid = table.assign(abs_err=table[f"{name}_err"].abs()).pivot_table(
            index="camber", columns="alpha_deg", values="abs_err", aggfunc="mean")
        im = ax.imshow(grid.to_numpy(), aspect="auto", origin="lower", cmap="viridis",
                       extent=(grid.columns.min(), grid.columns.max(), -0.5, len(grid.index) - 0.5))
        ax.set_yticks(range(len(grid.index)), [f"{c:.3g}" for c in grid.index])
        ax.set_xlabel("alpha [deg]")
        ax.set_ylabel("camber [chord fraction]")
        ax.set_title(f"|{name.upper()} error|")
        fig.colorbar(im, ax=ax)
    fig.suptitle(title)
    return fig


def plot_lift_surface(rom: PIROM, re: float, alpha_range=None, camber_range=None, n: int = 60) -> Figure:
    """Predicted CL over an (alpha, camber) grid at one Reynolds number (contours), envelope outlined."""
    env = rom.envelope
    a = np.linspace(*(alpha_range or env["alpha_deg"]), n)
    c = np.linspace(*(camber_range or env["camber"]), n)
    aa, cc = np.meshgrid(a, c)
    cl, cd = rom.predict(aa, cc, np.full_like(aa, re))
    fig, axes = _grid(2, 5.0, 4.0)
    for ax, values, label in ((axes[0], cl, "CL"), (axes[1], cl / cd, "CL/CD")):
        cs = ax.contourf(aa, cc, values, levels=20, cmap="viridis")
        ax.contour(aa, cc, values, levels=10, colors="k", linewidths=0.4)
        fig.colorbar(cs, ax=ax)
        ax.set_xlabel("alpha [deg]")
        ax.set_ylabel("camber [chord fraction]")
        ax.set_title(f"predicted {label} at Re {re:.3g}")
    return fig


def plot_speed(speed: dict[str, float]) -> Figure:
    """Bar chart (log scale) of time per prediction."""
    bars = [("XFOIL cold", speed.get("xfoil_query_ms", np.nan) * 1e3),
            ("XFOIL in sweep", speed.get("xfoil_sweep_point_ms", np.nan) * 1e3),
            ("ROM single", speed.get("rom_query_us", np.nan)),
            ("ROM batched", speed.get("rom_batch_us_per_query", np.nan))]
    if "neuralfoil_query_us" in speed:
        bars += [("NeuralFoil single", speed["neuralfoil_query_us"]),
                 ("NeuralFoil batched", speed["neuralfoil_batch_us_per_query"])]
    fig = Figure(figsize=(8, 4), layout="constrained")
    ax = fig.subplots()
    labels, values = zip(*bars)
    colours = ["tab:red", "tab:orange", "tab:blue", "tab:cyan", "tab:green", "tab:olive"]
    rects = ax.bar(labels, values, color=colours[: len(bars)])
    ax.bar_label(rects, labels=[f"{v:.3g} µs" for v in values], fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("time per prediction [µs]")
    ax.set_title(f"NACA 2412, Re 1e6, α 5°: ROM {speed.get('speedup_vs_xfoil', np.nan):.3g}× faster than cold XFOIL")
    ax.tick_params(axis="x", labelsize=8)
    return fig


def plot_training_history(history: pd.DataFrame, title: str = "") -> Figure:
    fig = Figure(figsize=(6, 4), layout="constrained")
    ax = fig.subplots()
    if len(history):
        ax.semilogy(history["epoch"], history["train_loss"], label="train")
        if history["val_loss"].notna().any():
            ax.semilogy(history["epoch"], history["val_loss"], label="val")
            best = history.loc[history["val_loss"].idxmin()]
            ax.axvline(best["epoch"], color="k", ls=":", label=f"best epoch {int(best['epoch'])}")
        ax.legend()
    ax.set_xlabel("epoch")
    ax.set_ylabel("weighted MSE of standardised residuals")
    ax.set_title(title or "training history")
    ax.grid(alpha=0.3)
    return fig
