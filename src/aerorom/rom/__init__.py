"""Physics-informed reduced-order model: ``PIROM.load(dir).predict(alpha_deg, camber, re)``."""

from aerorom.rom.pirom import PIROM

__all__ = ["PIROM"]
