"""Prediction time of the PI-ROM against XFOIL (a cold process and a point inside a sweep) and NeuralFoil."""

from __future__ import annotations

import tempfile
import time
import timeit
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from aerorom.data import xfoil
from aerorom.data.tables import FLAP_COLUMN
from aerorom.rom.neuralfoil import flapped_kulfan_parameters, kulfan_parameters, neuralfoil_available
from aerorom.rom.query import EnvelopePolicy

# The speed case: NACA 2412, Re 1e6, alpha 5 deg; a flapped section's model is timed on its own section
# (the S1223 with its flap at 10 deg: XFOIL loads the coordinate file and deflects the flap, as its data were made).
SPEED_CASE = {"airfoil": "NACA2412", "camber": 0.02, "re": 1e6, "alpha_deg": 5.0}
FLAP_SPEED_CASE = {"airfoil": "s1223", FLAP_COLUMN: 10.0, "re": 1e6, "alpha_deg": 5.0}


def speed_case(rom: EnvelopePolicy) -> dict:
    """The case a model is timed on: :data:`FLAP_SPEED_CASE` for a flapped section's, else :data:`SPEED_CASE`."""
    return FLAP_SPEED_CASE if rom.inputs[1] == FLAP_COLUMN else SPEED_CASE


def case_label(case: dict) -> str:
    """``NACA2412, Re 1e+06, α 5°`` (with the flap angle of a flapped section's case)."""
    flap = f" flap {case[FLAP_COLUMN]:g}°" if FLAP_COLUMN in case else ""
    return f"{case['airfoil']}{flap}, Re {case['re']:.3g}, α {case['alpha_deg']:g}°"


def _per_call_seconds(fn, number: int, repeats: int) -> tuple[float, float]:
    """(best, median) seconds per call over ``repeats`` timeit runs: best is the code's cost, median its noise."""
    runs = sorted(t / number for t in timeit.repeat(fn, number=number, repeat=repeats))
    return runs[0], runs[len(runs) // 2]


def time_single_point(
    airfoil: str, re: float, alpha: float, ncrit: float = 9.0, repeats: int = 1, flap_deg: float | None = None
) -> float:
    """Median wall seconds for a cold XFOIL process to load the airfoil and solve one viscous point.

    This is what one ad-hoc XFOIL query costs a controller that has no model: process start, paneling, inviscid
    and viscous solution, polar write (with ``flap_deg``: the flap deflected and the section re-panelled first).
    """

    def one(path: Path) -> float:
        start = time.perf_counter()
        xfoil.run_polar(airfoil, re, [alpha], ncrit, path, flap_deg=flap_deg)
        return time.perf_counter() - start

    return _median_run(repeats, one)


def time_sweep_per_point(
    airfoil: str,
    re: float,
    alphas: Sequence[float],
    ncrit: float = 9.0,
    repeats: int = 1,
    flap_deg: float | None = None,
) -> float:
    """Median over repeats of the mean wall seconds XFOIL spends per angle inside one sweep.

    Measured from sending ``ALFA`` to XFOIL's next prompt, so process start-up and paneling are excluded: the
    marginal cost of one more point when XFOIL is already running and warm-started from its neighbour.
    """

    def mean_point(path: Path) -> float:
        run = xfoil.run_polar_detailed(airfoil, re, alphas, ncrit, path, flap_deg=flap_deg)
        return sum(run.point_seconds.values()) / len(run.point_seconds)

    return _median_run(repeats, mean_point)


def _median_run(repeats: int, measure: Callable[[Path], float]) -> float:
    """The median of ``measure(polar_path)`` over ``repeats`` runs, each writing its own polar file."""
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats}")
    xfoil.fpe_shim()  # keep the one-off compile out of the timing
    with tempfile.TemporaryDirectory(prefix="aerorom-xfoil-timing-") as work:
        values = sorted(measure(Path(work) / f"t{i}.pol") for i in range(repeats))
    return values[len(values) // 2]


# Calls of the slow references per timing: a NeuralFoil call or an XFOIL sweep costs milliseconds to seconds, so a
# handful of them gives its per-query time to a few per cent, which its ratio to the ROM's does not need finer.
REFERENCE_CALLS = 5
REFERENCE_REPEATS = 3


def speed_benchmark(
    rom: EnvelopePolicy,
    n_single: int = 2000,
    n_batch: int = 10000,
    repeats: int = 5,
    xfoil_repeats: int = 3,
    sweep_alphas: Sequence[float] = tuple(np.arange(-5.0, 15.5, 0.5)),
    neuralfoil: bool = True,
    case: dict | None = None,
) -> dict[str, float]:
    """ROM single-query latency and batched throughput vs XFOIL (cold process and per point in a sweep).

    Same case for all (default :data:`SPEED_CASE`, :data:`FLAP_SPEED_CASE` for a flapped section's model).
    Speedups are XFOIL time / ROM time. The ROM's
    figures are the best of ``repeats`` runs; XFOIL's cold query the median of ``xfoil_repeats`` processes, its
    sweep point the mean over one sweep of ``sweep_alphas``; NeuralFoil's the best of :data:`REFERENCE_REPEATS`
    runs of :data:`REFERENCE_CALLS` calls (a batch of up to 10,000 queries: one call).
    """
    shape = rom.inputs[1]
    case = dict(speed_case(rom) if case is None else case)
    a, c, r = float(case["alpha_deg"]), float(case[shape]), float(case["re"])
    flap = case.get(FLAP_COLUMN)
    # the source study's case (Re 1e6) lies outside the paper models' envelope (Re 3e5-8e5): timed as extrapolated
    rom.predict(a, c, r, outside="extrapolate")  # warm-up
    single, single_median = _per_call_seconds(lambda: rom.predict(a, c, r, outside="extrapolate"), n_single, repeats)
    rng = np.random.default_rng(0)
    env = rom.envelope
    ab, cb = rng.uniform(*env["alpha_deg"], n_batch), rng.uniform(*env[shape], n_batch)
    rb = np.exp(rng.uniform(np.log(env["re"][0]), np.log(env["re"][1]), n_batch))
    batch, _ = _per_call_seconds(lambda: rom.predict(ab, cb, rb), 1, repeats)
    out = {
        "rom_query_us": single * 1e6,
        "rom_query_us_median": single_median * 1e6,
        "rom_batch_us_per_query": batch / n_batch * 1e6,
        "rom_batch_size": float(n_batch),
    }
    cold = time_single_point(case["airfoil"], r, a, repeats=xfoil_repeats, flap_deg=flap)
    # one sweep already times every one of its angles: its mean per point needs no repeat
    sweep = time_sweep_per_point(case["airfoil"], r, list(sweep_alphas), repeats=1, flap_deg=flap)
    out.update(
        {
            "xfoil_query_ms": cold * 1e3,
            "xfoil_sweep_point_ms": sweep * 1e3,
            "speedup_vs_xfoil": cold / single,
            "speedup_vs_xfoil_sweep": sweep / single,
            "speedup_batch_vs_xfoil_sweep": sweep / (batch / n_batch),
        }
    )
    if neuralfoil and neuralfoil_available():
        import neuralfoil as nf

        # what a call costs does not depend on the flapped frame (turn, chord): the geometry is all it needs
        airfoil = case["airfoil"]
        kulfan = kulfan_parameters(airfoil) if flap is None else flapped_kulfan_parameters(airfoil, flap)[0]
        nf_single, _ = _per_call_seconds(
            lambda: nf.get_aero_from_kulfan_parameters(kulfan, alpha=a, Re=r, model_size="xlarge"),
            REFERENCE_CALLS,
            REFERENCE_REPEATS,
        )
        nb = min(n_batch, 10000)
        nf_batch, _ = _per_call_seconds(
            lambda: nf.get_aero_from_kulfan_parameters(kulfan, alpha=ab[:nb], Re=rb[:nb], model_size="xlarge"),
            1,
            REFERENCE_REPEATS,
        )
        out.update({"neuralfoil_query_us": nf_single * 1e6, "neuralfoil_batch_us_per_query": nf_batch / nb * 1e6})
    return out
