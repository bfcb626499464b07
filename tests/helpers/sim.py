"""Shared real inputs of the SIM tests (no tests here): a small real XFOIL table and a briefly trained PI-ROM.

Both are computed once per test process (XFOIL ~8 short polars, the ROM a few hundred epochs on 1 thread).
"""

from __future__ import annotations

import atexit
import functools
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from aerorom.data.polars import parse_polar
from aerorom.data.xfoil import PolarJob, run_polars
from aerorom.simulation.aero import RomAero, XfoilTableAero

REPO = Path(__file__).resolve().parents[2]
TRACKS_DIR = (REPO / ".." / "shared" / "tracks").resolve()
AIRFOILS = {"NACA0012": 0.0, "NACA1212": 0.01, "NACA2412": 0.02, "NACA4412": 0.04}
TABLE_RE = (3e5, 1e6)
TABLE_ALPHAS = tuple(float(a) for a in np.arange(-5.0, 15.01, 1.0))


def _scratch(prefix: str) -> Path:
    """A temporary folder removed when the test process exits."""
    path = Path(tempfile.mkdtemp(prefix=prefix))
    atexit.register(shutil.rmtree, path, True)
    return path


@functools.lru_cache(maxsize=1)
def xfoil_frame() -> pd.DataFrame:
    """Real XFOIL polars on a coarse grid (4 cambers x 2 Re x alpha -5..15 step 1), in the dataset's columns."""
    work = _scratch("aerorom-sim-xfoil-")
    jobs = [
        PolarJob(foil, re, TABLE_ALPHAS, work / f"{foil}_{int(re)}.pol", timeout_s=60.0)
        for foil in AIRFOILS
        for re in TABLE_RE
    ]
    rows = []
    for result in run_polars(jobs, workers=2, progress=False):
        polar = parse_polar(result.path)
        for alpha, cl, cd in zip(polar["alpha"], polar["CL"], polar["CD"]):
            rows.append(
                {
                    "airfoil": result.job.airfoil,
                    "camber": AIRFOILS[result.job.airfoil],
                    "re": result.job.re,
                    "ncrit": 9.0,
                    "alpha_deg": alpha,
                    "cl": cl,
                    "cd": cd,
                    "outlier": False,
                }
            )
    return pd.DataFrame(rows)


@functools.lru_cache(maxsize=1)
def table_csv() -> Path:
    path = _scratch("aerorom-sim-table-") / "all.csv"
    xfoil_frame().to_csv(path, index=False)
    return path


@functools.lru_cache(maxsize=1)
def plant() -> XfoilTableAero:
    return XfoilTableAero().fit(xfoil_frame())


@functools.lru_cache(maxsize=1)
def rom_dir() -> Path:
    """A real PI-ROM trained briefly on the XFOIL table (ROM workstream's trainer), saved like aerorom-train does."""
    from aerorom.rom.config import ModelConfig
    from aerorom.rom.train import fit_pirom

    torch.set_num_threads(1)
    frame = xfoil_frame()
    cfg = ModelConfig(epochs=300, width=16, eval_every=50)
    rom, _ = fit_pirom(frame, None, cfg, seed=0, progress=False)
    folder = _scratch("aerorom-sim-rom-") / "tiny"
    rom.save(folder)
    return folder


def rom_aero() -> RomAero:
    return RomAero.load(rom_dir())


WING_CSV = REPO / "data" / "processed" / "wing" / "all.csv"


@functools.lru_cache(maxsize=1)
def wing_plant() -> XfoilTableAero:
    """The committed wing dataset's XFOIL table (NACA m412, camber 0-6 %, 12 Re 1.5e5-2e6, alpha -8..20): the
    project's plant."""
    return XfoilTableAero.from_csv(WING_CSV)


@functools.lru_cache(maxsize=2)
def wing_rom_dir(name: str = "iteration2") -> Path:
    """A small PI-ROM trained for a few epochs on the wing train split (the wing model's envelope), with the
    iteration1 (no lift input, additive drag) or iteration2 (lift input, positive drag) architecture."""
    from aerorom.data.tables import read_table
    from aerorom.rom.config import ModelConfig
    from aerorom.rom.train import fit_pirom

    torch.set_num_threads(1)
    frame = read_table(WING_CSV.with_name("train.csv"), drop_outliers=True)
    arch = {"iteration1": dict(lift_input=False, positive_drag=False), "iteration2": {}}[name]
    cfg = ModelConfig(name=name, epochs=150, width=16, eval_every=50, **arch)
    rom, _ = fit_pirom(frame, None, cfg, seed=0, progress=False)
    folder = _scratch("aerorom-sim-wing-rom-") / name
    rom.save(folder)
    return folder


SECTION_CSV = REPO / "data" / "processed" / "section" / "all.csv"


@functools.lru_cache(maxsize=1)
def section_plant() -> XfoilTableAero:
    """The committed section dataset's XFOIL table (the S1223 with its plain flap at -10..25 deg, 12 Re
    1.5e5-2e6, alpha -8..20): the flapped wing's plant."""
    return XfoilTableAero.from_csv(SECTION_CSV)


# ------------------------------------------------------------------------------ cars, controllers, track files
GRIP_TOLERANCE = 1e-3  # the load-transfer fixed point (Aitken-extrapolated) is exact only for constant mu


def vehicle(name: str = "default", **overrides):
    """A car from conf/vehicle/<name>.yaml with the real XFOIL table as its wing's plant."""
    from aerorom.apps import vehicle_from_conf

    return vehicle_from_conf(name, plant(), **overrides)


def controller(kind: str, car, track=None, **overrides):
    """A ``kind`` controller deciding with the real XFOIL table (``overrides``: ControllerConfig fields)."""
    from aerorom.simulation.control import ControllerConfig, build_controller

    return build_controller(ControllerConfig(kind=kind, **overrides), plant(), car, track)


def write_track(path: Path, rows: list[str], header: str = "# x_m,y_m") -> Path:
    """A track CSV with ``header`` and one ``x,y`` row per entry of ``rows``."""
    path.write_text(header + "\n" + "\n".join(rows) + "\n")
    return path


def ring_rows(n: int = 200, radius: float = 100.0) -> list[str]:
    """``x,y`` rows of a circle of ``radius`` m sampled at ``n`` points (not repeating the first)."""
    theta = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return [f"{radius * np.cos(t):.4f},{radius * np.sin(t):.4f}" for t in theta]


def sim_overrides(*extra: str) -> list[str]:
    """aerorom-simulate overrides that use this module's XFOIL table and the shared tracks, QSS solver."""
    return [f"aero.table_csv={table_csv()}", f"paths.tracks_dir={TRACKS_DIR}", "sim.method=qss", *extra]


def branch_cars():
    """Cars that between them take every branch of the acceleration limit: no load transfer and all-wheel drive on a
    flat power curve (default), load transfer with rear drive, a weak front brake side and gears (f1), the f1 with
    all-wheel drive and a plain front brake, and a default car with load transfer and mu so load-sensitive that the
    20 % friction floor binds."""
    import dataclasses

    from aerorom.apps import vehicle_from_conf
    from aerorom.simulation.vehicle import build_vehicle

    default, f1 = vehicle_from_conf("default", plant()), vehicle_from_conf("f1", plant())
    return [
        default,
        f1,
        build_vehicle(dataclasses.replace(f1.cfg, driven_axle="both", front_brake_weak_side=False), plant()),
        build_vehicle(dataclasses.replace(default.cfg, cog_height_m=0.45, mu_load_sensitivity=9e-4), plant()),
    ]
