"""Every controller against `fixed` and `drs` on several tracks, deciding with the ROM and with the XFOIL table.

The table answers the study's questions at once: what each controller gains over a fixed wing and over a DRS, and
what deciding with the ROM costs against having XFOIL itself in the loop (rom_minus_table_s, target <= 0.05 s).
:func:`laps_table` makes the same comparison from laps already driven (the pipeline's ``aerorom-simulate``
experiments' metrics files), without driving them again.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import multiprocessing
import os
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from aerorom.config import require
from aerorom.simulation.aero import AeroModel
from aerorom.simulation.control import CONTROLLERS, SOLVERS, ControllerConfig, build_controller
from aerorom.simulation.lap import SimConfig, simulate_lap
from aerorom.simulation.track import Track
from aerorom.simulation.vehicle import Vehicle

DECIDERS = ("rom", "xfoil_table")  # the aero models an active controller can decide with (CompareConfig.deciders)
PASSIVE = ("fixed", "drs", "curvature", "two_mode", "oracle")  # these never query an aero model (one row each)
QSS_ONLY = tuple(SOLVERS)  # the oracle exists only in the quasi-steady solver: left out of an ODE comparison
COLUMNS = tuple(
    "track vehicle controller aero lap_time_s energy_drag_kj energy_wing_drag_kj v_max_kmh v_min_kmh "
    "controller_step_mean_ms controller_step_p99_ms rom_out_of_envelope_frac".split()
)


@dataclass
class CompareConfig:
    """Schema of the ``compare`` node (the ``aerorom-compare`` app)."""

    method: str = "qss"  # lap solver for every row (sim.method)
    sprint_vehicle: str = "default"  # conf/vehicle/<name>.yaml on the synthetic sprint
    circuit_vehicle: str = "f1"  # ... and on the real circuits
    circuits: list[str] = field(
        default_factory=lambda: ["Spielberg", "Catalunya", "Hockenheim", "Budapest", "Montreal", "Sakhir"]
    )
    out_dir: str = "reports/lap_compare"  # table (CSV, Markdown) and bar plots
    metrics_file: str | None = None  # headline figures as JSON (DVC metrics)
    # processes driving the laps (each lap is independent: the same table whatever the number); 0 = one per core
    workers: int = 0
    # controller -> experiment whose laps (paths.metrics_dir/simulate/<experiment>/<circuit>.json) make the table
    # instead of driving laps (laps_table; it needs fixed and oracle); empty: drive every controller
    laps: dict[str, str] = field(default_factory=dict)
    # what the active controllers decide with: rom (model.name's PI-ROM), xfoil_table (the plant's own table)
    deciders: list[str] = field(default_factory=lambda: list(DECIDERS))
    # an earlier table (this app's CSV) whose laps are taken as they are, not driven again: the pipeline's
    # compare_table stage drives the laps that do not decide with the ROM, so a new wing model re-drives only its own
    driven: str | None = None

    def __post_init__(self):
        require(self.method in ("ode", "qss"), f"compare.method must be ode|qss, got {self.method!r}")
        require(self.workers >= 0, f"compare.workers must be >= 0, got {self.workers}")
        require(all(bool(c) for c in self.circuits), f"compare.circuits must be circuit names, got {self.circuits}")
        require(
            bool(self.deciders) and set(self.deciders) <= set(DECIDERS),
            f"compare.deciders must be a non-empty list of {'|'.join(DECIDERS)}, got {self.deciders}",
        )
        require(
            not self.laps or {"fixed", "oracle"} <= set(self.laps),
            f"compare.laps needs a fixed and an oracle experiment (the share of the oracle's gain), got {self.laps}",
        )


def compare_controllers(
    cases: list[tuple[Track, Vehicle]],
    plant: AeroModel,
    deciders: dict[str, AeroModel],
    base_cfg: ControllerConfig | None = None,
    kinds=(*CONTROLLERS, *SOLVERS),
    sim: SimConfig | None = None,
    progress: bool = True,
    workers: int = 1,
    driven: pd.DataFrame | None = None,
) -> pd.DataFrame:
    """One row per (track, controller, aero): lap time, drag energy, deltas vs fixed and drs, ROM minus table.

    ``workers`` > 1 drives the laps in that many spawned processes (0: one per core); the rows come back in order,
    equal to a serial run's. ``driven``: laps driven before (rows of an earlier table, e.g. :func:`read_driven`'s);
    a lap whose (track, vehicle, controller, aero) is among them is taken from there, the others are driven."""
    base_cfg = base_cfg or ControllerConfig()
    if (sim or SimConfig()).method != "qss":
        kinds = tuple(k for k in kinds if k not in QSS_ONLY)
    jobs = [
        (track, car, kind, name)
        for track, car in cases
        for kind in kinds
        # a two-wing car's strategy (two_mode) only where the car has a front wing
        if car.has_front_wing or not getattr(CONTROLLERS.get(kind), "needs_front_wing", False)
        for name in (["none"] if kind in PASSIVE else list(deciders))
    ]
    known = {} if driven is None else {tuple(r[k] for k in COLUMNS[:4]): r for r in driven.to_dict("records")}
    keys = [(track.name, car.name, kind, name) for track, car, kind, name in jobs]
    todo = [job for job, key in zip(jobs, keys) if key not in known]
    lap = functools.partial(_lap_row, plant, deciders, base_cfg, sim)
    workers = min(workers or os.cpu_count() or 1, len(todo))
    if workers > 1:  # spawned: no worker inherits the parent's threads or open stores
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            new = list(tqdm(pool.map(lap, todo), total=len(todo), desc="laps", disable=not progress))
    else:
        new = [lap(job) for job in tqdm(todo, desc="laps", disable=not progress)]
    fresh = iter(new)
    rows = [known[key] if key in known else next(fresh) for key in keys]
    return add_deltas(pd.DataFrame(rows, columns=list(COLUMNS)))


def read_driven(path: str | os.PathLike) -> pd.DataFrame:
    """An earlier comparison table (this module's CSV) for ``compare_controllers(driven=...)``."""
    if not Path(path).is_file():
        raise FileNotFoundError(f"compare.driven: no table at {path} (run the stage that writes it first)")
    table = pd.read_csv(path)
    if missing := [c for c in COLUMNS if c not in table]:
        raise ValueError(f"{path}: not a comparison table, missing columns {missing}")
    return table


def _lap_row(plant: AeroModel, deciders: dict[str, AeroModel], base_cfg: ControllerConfig, sim, job) -> dict:
    """One row of the table: ``job`` is (track, car, controller kind, decider name), driven with the plant."""
    track, car, kind, name = job
    aero = plant if name == "none" else deciders[name]
    ctl = build_controller(dataclasses.replace(base_cfg, kind=kind), aero, car, track)
    m = simulate_lap(track, car, ctl, plant, sim).metrics
    return {
        "track": track.name,
        "vehicle": car.name,
        "controller": kind,
        "aero": name,
        **{k: m[k] for k in COLUMNS[4:]},
    }


def add_deltas(table: pd.DataFrame) -> pd.DataFrame:
    out = table.copy()
    for ref in ("fixed", "drs"):
        base = out[out["controller"] == ref].set_index("track")
        out[f"delta_vs_{ref}_s"] = out["lap_time_s"] - out["track"].map(base["lap_time_s"])
        out[f"drag_energy_vs_{ref}_kj"] = out["energy_drag_kj"] - out["track"].map(base["energy_drag_kj"])
    # each controller's gain over the fixed wing as a share of the oracle's (100 %: all an active wing can give)
    oracle_gain = -out[out["controller"] == "oracle"].set_index("track")["delta_vs_fixed_s"]
    gain = -out["delta_vs_fixed_s"]
    out["gain_vs_fixed_pct_of_oracle"] = 100.0 * gain / out["track"].map(oracle_gain) + 0.0  # no -0.0
    table_time = out[out["aero"] == "xfoil_table"].set_index(["track", "controller"])["lap_time_s"]
    keys = list(zip(out["track"], out["controller"]))
    out["rom_minus_table_s"] = [
        row.lap_time_s - table_time.get(key, np.nan) if row.aero == "rom" else np.nan
        for row, key in zip(out.itertuples(), keys)
    ]
    return out


def summary(table: pd.DataFrame) -> dict:
    """Headline figures: mean gains of each ROM-decided controller and the worst ROM-vs-table gap (a
    :func:`laps_table`, which has neither a decider nor step times: the mean gains only)."""
    out = {}
    active = table[table["aero"].isin(["rom", "none"])] if "aero" in table else table
    for kind, group in active.groupby("controller"):
        out[f"{kind}_mean_delta_vs_fixed_s"] = float(group["delta_vs_fixed_s"].mean())
        share = group["gain_vs_fixed_pct_of_oracle"] if "gain_vs_fixed_pct_of_oracle" in group else None
        if share is not None and share.notna().any():
            out[f"{kind}_mean_gain_pct_of_oracle"] = float(share.mean())
        shift = group[BALANCE_SHIFT] if BALANCE_SHIFT in group else None
        if shift is not None and shift.notna().any():  # a two-wing car's laps: the worst shift on any circuit
            out[f"{kind}_{BALANCE_SHIFT}"] = float(shift.max())
    if "rom_minus_table_s" not in table:
        return out
    gap = table["rom_minus_table_s"].abs()
    out["rom_minus_table_max_abs_s"] = float(gap.max()) if gap.notna().any() else float("nan")
    out["controller_step_p99_ms_max"] = float(table["controller_step_p99_ms"].max())
    return out


LAPS_COLUMNS = ("track", "controller", "experiment", "lap_time_s", "energy_drag_kj", "energy_wing_drag_kj")
# a two-wing car's laps (vehicle=f1_2026) also carry the largest shift of the aero balance (front share of the
# downforce) from its Corner Mode value [percentage points]; a single-wing lap has no such metric
BALANCE_SHIFT = "aero_balance_shift_max_pct"
LAPS_OPTIONAL = (BALANCE_SHIFT,)


def laps_table(metrics_dir: str | Path, experiments: Mapping[str, str], circuits: Sequence[str]) -> pd.DataFrame:
    """The controllers' laps side by side, from the metrics files the laps wrote (no lap is driven again).

    Parameters
    ----------
    metrics_dir : str or Path
        Folder of ``<experiment>/<circuit>.json``: ``aerorom-simulate``'s ``publish.metrics_file`` of each lap.
    experiments : mapping of str to str
        Controller label (``fixed``, ``drs``, ``predictive``, ``oracle``, ``two_mode``, ``partial``, ...) -> the
        experiment that drove it; any label names a row, but it needs ``fixed`` and ``oracle`` (the share of the
        oracle's gain is measured between them) and the deltas against DRS need ``drs`` (NaN without it).
    circuits : sequence of str
        The circuits, in the table's order.

    Returns
    -------
    pandas.DataFrame
        One row per (circuit, controller): lap time [s], drag energy and the wing's share of it [kJ], the deltas
        against fixed and drs (:func:`add_deltas`: s and kJ) and ``gain_vs_fixed_pct_of_oracle``, the gain over the
        fixed wing as a share of the oracle's, ``100 (fixed - lap) / (fixed - oracle)`` [%]; and, where the laps'
        metrics carry it (a two-wing car's), ``aero_balance_shift_max_pct`` [percentage points], NaN for a lap
        without it.

    Raises
    ------
    FileNotFoundError
        A lap's metrics file is missing (the message names it: run that experiment's laps first).
    """
    rows: list[dict[str, object]] = []
    for track in circuits:
        for controller, experiment in experiments.items():
            path = Path(metrics_dir) / experiment / f"{track}.json"
            if not path.is_file():
                raise FileNotFoundError(f"no lap metrics at {path}: run aerorom-simulate experiment={experiment}")
            metrics = json.loads(path.read_text())
            row: dict[str, object] = {"track": track, "controller": controller, "experiment": experiment}
            row |= {"aero": "none", **{k: float(metrics[k]) for k in LAPS_COLUMNS[3:]}}
            rows.append(row | {k: float(metrics[k]) for k in LAPS_OPTIONAL if k in metrics})
    table = add_deltas(pd.DataFrame(rows))
    return table.drop(columns=["aero", "rom_minus_table_s"])
