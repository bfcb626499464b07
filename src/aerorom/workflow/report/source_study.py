"""The source study's published figures (Tables 1-4 of the paper in ``shared/seed/paper.txt``) and this
project's targets: the one place these numbers are written down."""

from __future__ import annotations

# The source study's published figures (Tables 1-4 of the paper); its Table 4 track is its own synthetic one.
SOURCE_ACCURACY = {  # (iteration, coefficient) -> metrics; iteration 2 left CL unchanged ("no different")
    ("iteration1", "cl"): {"mae": 0.0298, "r2": 0.9959, "nmape": 1.370},
    ("iteration1", "cd"): {"mae": 0.0046, "r2": 0.5583, "nmape": 11.810},
    ("iteration2", "cd"): {"mae": 0.0034, "r2": 0.7467, "nmape": 8.730},
}
SOURCE_SPEED = {"xfoil_query_ms": 2.4081, "rom_query_us": 90.6, "speedup_vs_xfoil": 26.58}
SOURCE_LAP = {  # experiment -> (lap time s, energy lost kJ)
    "fixed": (19.44, 7.77),
    "iteration1": (10.84, 161.90),
    "iteration2": (10.68, 20.65),
    "iteration3": (18.24, 2.16),
}
# The source study's iteration-2 headline figures, keyed like this project's metrics.
PAPER = {
    "test_cl_mae": SOURCE_ACCURACY[("iteration1", "cl")]["mae"],
    "test_cd_mae": SOURCE_ACCURACY[("iteration2", "cd")]["mae"],
    "test_cl_r2": SOURCE_ACCURACY[("iteration1", "cl")]["r2"],
    "test_cd_r2": SOURCE_ACCURACY[("iteration2", "cd")]["r2"],
    "speedup_vs_xfoil": SOURCE_SPEED["speedup_vs_xfoil"],
}
# The targets on the paper test split: metric -> (bound, "max" | "min").
TARGETS = {
    "test_cl_mae": (0.003, "max"),
    "test_cd_mae": (0.00018, "max"),
    "test_cl_r2": (0.999, "min"),
    "test_cd_r2": (0.997, "min"),
    "grid_cd_nonpositive": (0.0, "max"),
    "rom_query_us": (10.0, "max"),
    "speedup_vs_xfoil": (1000.0, "min"),
}

# The wing model's targets on its interpolation test split (held-out cambers and Reynolds numbers): about half
# of NeuralFoil's error there, and physical everywhere in the envelope.
WING_TARGETS = {
    "test_cl_mae": (0.002, "max"),
    "test_cd_mae": (0.0001, "max"),
    "test_cl_r2": (0.9995, "min"),
    "test_cd_r2": (0.999, "min"),
    "grid_cd_nonpositive": (0.0, "max"),
    "rom_query_us": (20.0, "max"),
}

# Issue 23's pipeline time targets (wall seconds of a full `dvc repro` on the 2-core reference machine): label ->
# (which stages, bound s). A stage belongs to a group when its name starts with one of the prefixes.
PIPELINE_TIME_TARGETS = {
    "dvc repro (every stage)": (("",), 600.0),
    "ROM training (train@*, distill)": (("train@", "distill"), 180.0),  # distill: the earlier wing model
    "laps (sprint@*, simulate@*)": (("sprint@", "simulate@"), 120.0),
}


def source_accuracy(iteration: str, coef: str) -> dict[str, float]:
    """The source study's test metrics; its iteration 2 reused iteration 1's CL branch."""
    return SOURCE_ACCURACY.get((iteration, coef)) or SOURCE_ACCURACY[("iteration1", coef)]
