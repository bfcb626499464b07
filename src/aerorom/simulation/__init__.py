"""Lap simulation with the wing controller in the loop: ODE (SciPy) and quasi-steady-state solvers."""

from aerorom.simulation.lap import METRIC_KEYS, LapResult, SimConfig, mean_metrics, simulate_lap

__all__ = ["METRIC_KEYS", "LapResult", "SimConfig", "mean_metrics", "simulate_lap"]
