"""aerorom: an XFOIL-trained physics-informed reduced-order model driving an active rear wing.

Layers (imports point one way, left to right):
    io, config  ->  xfoil, polars, dataset  ->  physics  ->  rom  ->  track, vehicle, aero  ->  control  ->
    simulation  ->  tracking, report  ->  apps
"""

__version__ = "0.1.0"
