"""Seeded wind: a steady wind from a random direction plus gusts, so repeated trials differ reproducibly."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aerorom.config import require
from aerorom.simulation.track import Track

N_GUSTS = 3


@dataclass
class WindConfig:
    """Schema of `sim.wind`."""

    enabled: bool = False
    speed_mps: float = 3.0  # steady wind speed
    gust_mps: float = 1.0  # rms of the gusts
    seed: int | None = None  # null: the global seed (plus the trial number)

    def __post_init__(self):
        require(
            math.isfinite(self.speed_mps) and 0 <= self.speed_mps <= 40,
            f"sim.wind.speed_mps must be in [0, 40], got {self.speed_mps}",
        )
        require(
            math.isfinite(self.gust_mps) and 0 <= self.gust_mps <= 20,
            f"sim.wind.gust_mps must be in [0, 20], got {self.gust_mps}",
        )


class Wind:
    """Headwind component along the car's heading at (s, t): steady part from the track heading, gusts in time."""

    def __init__(self, track: Track, speed_mps: float = 0.0, gust_mps: float = 0.0, seed: int = 0):
        rng = np.random.default_rng(seed)
        self.track = track
        self.speed = float(speed_mps)
        self.direction = float(rng.uniform(0.0, 2.0 * math.pi))  # where the wind blows towards
        self.gust_amp = (gust_mps * math.sqrt(2.0 / N_GUSTS)) * np.ones(N_GUSTS)
        self.gust_freq = rng.uniform(0.05, 0.5, N_GUSTS)  # Hz
        self.gust_phase = rng.uniform(0.0, 2.0 * math.pi, N_GUSTS)
        self.is_calm = self.speed == 0.0 and gust_mps == 0.0

    def headwind(self, s, t):
        """Air speed minus ground speed (m/s): positive when the wind comes at the car (vectorised)."""
        if self.is_calm:
            return np.zeros_like(np.asarray(s, dtype=float)) if np.ndim(s) else 0.0
        steady = -self.speed * np.cos(self.direction - self.track.heading_at(s))
        t = np.asarray(t, dtype=float)
        gust = np.sum(self.gust_amp * np.sin(2 * math.pi * self.gust_freq * t[..., None] + self.gust_phase), axis=-1)
        out = steady + gust
        return float(out) if np.ndim(out) == 0 else out


def build_wind(cfg: WindConfig, track: Track, seed: int, trial: int = 0) -> Wind:
    if not cfg.enabled:
        return Wind(track)  # calm
    return Wind(track, cfg.speed_mps, cfg.gust_mps, (cfg.seed if cfg.seed is not None else seed) + trial)
