"""The XFOIL timing helpers of the speed comparison time real runs of the binary (the figures themselves are
benchmarks/rom_speed.py's)."""

from __future__ import annotations

import pytest

from aerorom.rom.speed import time_single_point, time_sweep_per_point


def test_timing_helpers_measure_real_runs():
    single = time_single_point("NACA2412", 1e6, 5.0)
    per_point = time_sweep_per_point("NACA2412", 1e6, [0, 1, 2, 3, 4, 5])
    assert 0.001 < single < 30 and 0.001 < per_point < 30


def test_timing_helpers_refuse_no_repeats():
    with pytest.raises(ValueError, match="repeats must be >= 1, got 0"):
        time_single_point("NACA2412", 1e6, 5.0, repeats=0)
