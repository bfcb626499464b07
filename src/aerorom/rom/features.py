"""Feature and target transforms shared by training (torch) and inference (NumPy), so the two cannot drift.

Features are raw physical quantities in a fixed order; standardisation with train-split statistics is stored as
scalers and, for inference, folded into the first layer's weights. Targets are the residuals the network learns:
``cl - cl_phys`` and either ``cd - cd_phys`` or, with ``positive_drag``, ``ln(cd) - ln(cd_phys)`` (a multiplicative
correction, so the final drag is positive by construction).
"""

from __future__ import annotations

import numpy as np

BASE_INPUTS = ("alpha_deg", "camber", "log_re")
#: The shape input a model may have instead of the camber: a flapped section's deflection [deg].
FLAP_INPUT = "flap_deg"
#: Every input a model config may name, in feature order (the shape, camber or flap, second).
INPUT_CHOICES = ("alpha_deg", "camber", FLAP_INPUT, "log_re")
LIFT_FEATURE = "cl_phys"
# Physics drag is floored before taking its log: keeps the multiplicative head defined far outside the data.
CD_FLOOR = 1e-4


def feature_names(inputs: list[str] | tuple[str, ...], lift_input: bool, lift_cl_phys: bool = False) -> list[str]:
    """All features the network may see: the physics CL is added if a branch gets it (the drag branch with
    ``lift_input``, the lift branch with ``lift_cl_phys``); ``inputs`` are checked by ``ModelConfig``."""
    names = [name for name in INPUT_CHOICES if name in inputs]
    return names + [LIFT_FEATURE] if lift_input or lift_cl_phys else names


RE_COUPLINGS = ("input", "linear")
#: The hidden activations a model may use: the one list of names. Training (``network.ACTIVATIONS``, torch) and
#: inference (``forward.ACTIVATIONS``, NumPy) implement each (a test checks).
ACTIVATION_NAMES = ("tanh", "sigmoid", "silu", "softplus", "relu")


def branch_columns(
    names: list[str], re_coupling: str = "input", lift_cl_phys: bool = False, drag_cl_phys: bool = True
) -> tuple[list[int], list[int], int | None]:
    """Hidden-layer input columns of the lift branch and the drag branch (each sees the physics CL only if its
    flag says so), and the ln Re column that multiplies the output with ``re_coupling="linear"`` (then ln Re is
    not a hidden-layer input; ``ModelConfig`` checks that there is one)."""
    re_column = names.index("log_re") if re_coupling == "linear" else None
    hidden = [i for i in range(len(names)) if i != re_column]
    lift = hidden if lift_cl_phys else [i for i in hidden if names[i] != LIFT_FEATURE]
    drag = hidden if drag_cl_phys else [i for i in hidden if names[i] != LIFT_FEATURE]
    return lift, drag, re_column


def build_features(names: list[str], alpha_deg, shape, re, cl_phys) -> np.ndarray:
    """The ``names`` columns; ``shape`` is the camber or the flap deflection, whichever ``names`` holds."""
    columns = {"alpha_deg": alpha_deg, "camber": shape, FLAP_INPUT: shape, "log_re": np.log(re), LIFT_FEATURE: cl_phys}
    return np.column_stack([np.asarray(columns[name], dtype=float).ravel() for name in names])


def residual_targets(cl, cd, cl_phys, cd_phys, positive_drag: bool) -> np.ndarray:
    """(N, 2) residuals the network is trained on (before standardisation)."""
    cl_res = np.asarray(cl, dtype=float) - cl_phys
    if positive_drag:
        cd = np.asarray(cd, dtype=float)
        if np.any(cd <= 0):
            raise ValueError("positive_drag needs strictly positive CD in the training data")
        cd_res = np.log(cd) - np.log(np.maximum(cd_phys, CD_FLOOR))
    else:
        cd_res = np.asarray(cd, dtype=float) - cd_phys
    return np.column_stack([cl_res, cd_res])


def apply_residuals(cl_phys, cd_phys, residuals: np.ndarray, positive_drag: bool) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of ``residual_targets``: final (CL, CD) from the physics values and the network output."""
    cl = cl_phys + residuals[..., 0]
    if positive_drag:
        cd = np.maximum(cd_phys, CD_FLOOR) * np.exp(residuals[..., 1])
    else:
        cd = cd_phys + residuals[..., 1]
    return cl, cd


def fit_scalers(features: np.ndarray, residuals: np.ndarray, names: list[str]) -> dict:
    """Mean/std of features and residual targets (train split only); a constant column gets std 1."""

    def std(x):
        s = x.std(axis=0)
        return np.where(s > 1e-12, s, 1.0)

    return {
        "feature_names": list(names),
        "feature_mean": features.mean(axis=0).tolist(),
        "feature_std": std(features).tolist(),
        "target_mean": residuals.mean(axis=0).tolist(),
        "target_std": std(residuals).tolist(),
    }
