"""The residual network evaluated in plain NumPy: the one evaluator of every inference path (a single query, a
batch, a seed ensemble).

Each member's state (``ResidualNetwork.state_dict()`` as NumPy arrays) becomes, per branch (lift, drag), a list of
float64 affine maps on the raw features ``RAW_FEATURES``: the input standardisation is folded into the first map
(features a branch does not see get zero weights), the output de-standardisation into the last, and layers with no
activation between them are multiplied into one map. The maps of all members and both branches are stacked, so a
layer is one ``matmul`` on a ``(members, 2, rows, width)`` array whatever the number of members.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.special import expit

from aerorom.rom.features import BASE_INPUTS, FLAP_INPUT, LIFT_FEATURE, apply_residuals, branch_columns, feature_names

#: The raw feature columns; the second is the model's shape, the camber or (a flapped section's) the flap deflection.
RAW_FEATURES = (*BASE_INPUTS, LIFT_FEATURE)
LOG_RE = RAW_FEATURES.index("log_re")
# Rows per pass of a batch: a chunk's activations (members x 2 branches x rows x width floats; 1 MB for the wing's
# four members) stay in cache whatever the batch size. 256 rows: a wing batch ~30 % faster than 1024 (4 MB a layer).
CHUNK_ROWS = 256
#: Fewest values for which ``tanh`` goes through ``exp`` (measured break-even here: 2000-4000 values; a single
#: query of a four-member ensemble is 512 values a layer).
EXP_TANH_MIN_SIZE = 4096


def tanh(h: np.ndarray, out: np.ndarray) -> np.ndarray:
    """``np.tanh(h)`` through ``exp`` by the exact identity ``tanh|h| = (1 - t) / (1 + t)``, ``t = exp(-2|h|)``,
    with ``h``'s sign: NumPy's float64 ``exp`` costs a fraction of its ``tanh`` an element, and the activation, not
    the matmul, sets a batch's cost. ``t`` is ``exp(-|h|)`` squared, so no product overflows for any finite ``h``;
    ``copysign`` keeps -0 and NaN as ``np.tanh`` does, and +-inf give +-1. Absolute error within 2 ulp of 1.
    Below :data:`EXP_TANH_MIN_SIZE` values (a single query's layer) it is ``np.tanh`` itself: there NumPy's fixed
    cost per call, not the per-value one, sets the price, and the identity takes eight calls to ``np.tanh``'s one."""
    if h.size < EXP_TANH_MIN_SIZE:
        return np.tanh(h, out=out)
    t = np.abs(h)
    np.negative(t, out=t)
    np.exp(t, out=t)
    np.multiply(t, t, out=t)
    num = np.subtract(1.0, t)
    t += 1.0
    np.divide(num, t, out=num)
    return np.copysign(num, h, out=out)


def _silu(h: np.ndarray, out: np.ndarray) -> np.ndarray:
    return np.multiply(h, expit(h), out=out)


def _softplus(h: np.ndarray, out: np.ndarray) -> np.ndarray:
    return np.logaddexp(0.0, h, out=out)


def _relu(h: np.ndarray, out: np.ndarray) -> np.ndarray:
    return np.maximum(h, 0.0, out=out)


#: The hidden activations as ``act(h, out)``; one per ``features.ACTIVATION_NAMES`` (as ``network.ACTIVATIONS``).
ACTIVATIONS = {"tanh": tanh, "sigmoid": expit, "silu": _silu, "softplus": _softplus, "relu": _relu}


def branch_maps(config: dict, scalers: dict, state: dict[str, np.ndarray]) -> list[list[tuple[np.ndarray, np.ndarray]]]:
    """The lift and the drag branch of one member as ``[(W, b), ...]`` on raw features; an activation follows the
    first ``config["depth"]`` maps. With ``re_coupling: linear`` the last map gives ``(f, g)`` and the residual is
    ``f + ln(Re) * g``; otherwise it gives the residual itself."""
    lift_cl_phys = bool(config.get("lift_cl_phys", False))
    names = feature_names(config["inputs"], config["lift_input"], lift_cl_phys)
    lift_cols, drag_cols, re_col = branch_columns(
        names, config.get("re_coupling", "input"), lift_cl_phys, bool(config["lift_input"])
    )
    mean, std = np.asarray(scalers["feature_mean"], float), np.asarray(scalers["feature_std"], float)
    # each feature's column among the raw ones (a flap angle takes the camber's)
    raw = np.array([RAW_FEATURES.index("camber" if name == FLAP_INPUT else name) for name in names])
    depth = int(config["depth"])
    branches = []
    for i, (prefix, columns) in enumerate((("lift", lift_cols), ("drag", drag_cols))):
        layers = sorted(int(key.split(".")[1]) for key in state if key.startswith(prefix + ".") and "weight" in key)
        maps = [(state[f"{prefix}.{j}.weight"], state[f"{prefix}.{j}.bias"]) for j in layers]  # float64 arrays
        # first map on raw features: W (x - m) / s + b
        w0, b0 = maps[0]
        scaled = w0 / std[columns]
        wide = np.zeros((w0.shape[0], len(RAW_FEATURES)))
        wide[:, raw[columns]] = scaled
        maps[0] = (wide, b0 - scaled @ mean[columns])
        w, b = maps[depth]
        for w_next, b_next in maps[depth + 1 :]:  # no activation in between: one map
            w, b = w_next @ w, w_next @ b + b_next
        t_mean, t_std = float(scalers["target_mean"][i]), float(scalers["target_std"][i])
        if re_col is None:
            w, b = w * t_std, b * t_std + t_mean
        else:  # f + z g with z = (ln Re - m) / s  ==  (f - m/s g) + ln Re (g / s), de-standardised
            shift, scale = mean[re_col] / std[re_col], t_std / std[re_col]
            w = np.vstack([(w[0] - shift * w[1]) * t_std, w[1] * scale])
            b = np.array([(b[0] - shift * b[1]) * t_std + t_mean, b[1] * scale])
        branches.append(maps[:depth] + [(w, b)])
    return branches


class Network:
    """The residual networks of one model or of K members (a seed ensemble), evaluated together.

    ``members``: ``(config, scalers, state)`` per member, ``state`` float64 arrays keyed as
    ``ResidualNetwork.state_dict()``; they must share depth, width, activation and ``re_coupling`` (a seed
    ensemble's members do).
    """

    def __init__(self, members: Sequence[tuple[dict, dict, dict[str, np.ndarray]]]):
        shapes = {
            (int(c["depth"]), int(c["width"]), str(c["activation"]), str(c.get("re_coupling", "input")))
            for c, _, _ in members
        }
        if len(shapes) != 1:
            raise ValueError(f"members must share depth, width, activation and re_coupling, got {sorted(shapes)}")
        self.depth, _, self.activation, coupling = shapes.pop()
        self.re_linear = coupling == "linear"
        self.n_members = len(members)
        maps = [branch_maps(*member) for member in members]
        # per layer, (K, 2, inputs, outputs) weights and (K, 2, 1, outputs) biases: member k's branch j (lift, drag)
        # is [k, j], so one ``h @ W + b`` evaluates every member and branch
        self.weights = [np.array([[branch[i][0].T for branch in m] for m in maps]) for i in range(self.depth + 1)]
        self.biases = [np.array([[branch[i][1][None, :] for branch in m] for m in maps]) for i in range(self.depth + 1)]

    def residuals(self, features: np.ndarray) -> np.ndarray:
        """``(K, rows, 4)`` raw features of each member (``RAW_FEATURES`` order; each member's own physics CL) ->
        ``(K, rows, 2)`` residuals (CL, CD) in the units of ``features.residual_targets``."""
        h = features[:, None]  # (K, 1, rows, 4): the first matmul broadcasts it over both branches
        act = ACTIVATIONS[self.activation]
        for i, (w, b) in enumerate(zip(self.weights, self.biases)):
            h = h @ w
            h += b
            if i < self.depth:
                act(h, out=h)
        y = h[..., 0] + features[:, None, :, LOG_RE] * h[..., 1] if self.re_linear else h[..., 0]  # (K, 2, rows)
        return y.transpose(0, 2, 1)


def _members_mean(network: Network | None, base: np.ndarray, a, c, log_re, positive_drag: bool):
    """The members' mean (CL, CD) from their baselines ``base`` (K, 2, rows: CL, CD; or 1, 2, rows: one baseline
    all members share) at raw inputs (rows,)."""
    if network is None:
        k = base.shape[0]
        return base[:, 0].sum(axis=0) / k, base[:, 1].sum(axis=0) / k
    k = network.n_members
    x = np.empty((k, base.shape[2], len(RAW_FEATURES)))
    x[..., 0], x[..., 1], x[..., LOG_RE] = a, c, log_re
    x[..., RAW_FEATURES.index(LIFT_FEATURE)] = base[:, 0]
    cl, cd = apply_residuals(base[:, 0], base[:, 1], network.residuals(x), positive_drag)
    return (cl[0], cd[0]) if k == 1 else (cl.sum(axis=0) / k, cd.sum(axis=0) / k)


def predict(
    network: Network | None, physics: Sequence, positive_drag: bool, alpha_deg, shape, re
) -> tuple[np.ndarray, np.ndarray]:
    """The members' mean (CL, CD) = physics + residual at 1-D float arrays of checked queries, in chunks of
    ``CHUNK_ROWS``. ``physics``: each member's ``PhysicsBaseline``, or one all members share; ``network`` None:
    physics only."""
    alpha_deg, shape, re = (np.asarray(v, dtype=np.float64) for v in (alpha_deg, shape, re))
    cl, cd = np.empty(alpha_deg.size), np.empty(alpha_deg.size)
    for lo in range(0, alpha_deg.size, CHUNK_ROWS):
        part = slice(lo, lo + CHUNK_ROWS)
        a, c, r = alpha_deg[part], shape[part], re[part]
        base = np.array([p.predict(a, c, r) for p in physics])
        cl[part], cd[part] = _members_mean(network, base, a, c, np.log(r), positive_drag)
    return cl, cd


def predict_one(
    network: Network | None, physics: Sequence, positive_drag: bool, alpha_deg: float, shape: float, re: float
) -> tuple[float, float]:
    """``predict`` of one query of Python floats, the physics in Python arithmetic (the control loop's path: what
    a query costs is NumPy's fixed cost per call, so it makes as few calls as it can)."""
    log_re = math.log(re)
    base = np.array([p.predict_scalar_log(alpha_deg, shape, log_re) for p in physics])[:, :, None]
    cl, cd = _members_mean(network, base, alpha_deg, shape, log_re, positive_drag)
    return float(cl[0]), float(cd[0])
