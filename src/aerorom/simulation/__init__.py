"""The simulation layer: a car with an active rear wing on a track given by its curvature, the ROM in the loop.

- :mod:`.track`, :mod:`.vehicle` (its wing's lifting line too), :mod:`.wind`: the world and the car (SI units);
- :mod:`.aero`: the section models a controller decides with (PI-ROM, XFOIL table, physics) and the plant;
- :mod:`.control`: wing controllers under actuator limits (one registry, ``CONTROLLERS``);
- :mod:`.ode`, :mod:`.qss`, :mod:`.lap`: the two lap solvers and :func:`simulate_lap`;
- :mod:`.experiment`, :mod:`.compare`, :mod:`.plots`: from configs to laps, tables and figures.

Imports the rom and data layers and nothing above them.
"""

from aerorom.simulation.lap import METRIC_KEYS, LapResult, SimConfig, mean_metrics, simulate_lap

__all__ = ["METRIC_KEYS", "LapResult", "SimConfig", "mean_metrics", "simulate_lap"]
