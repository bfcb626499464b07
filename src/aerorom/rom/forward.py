"""Pure-NumPy inference of the residual network: one query costs microseconds.

The torch state is turned into a short list of float64 affine maps: input standardisation is folded into the
first layer, output de-standardisation into the last, consecutive layers without an activation between them are
multiplied together, and the lift and drag branches are packed block-diagonally so each layer is one mat-vec.
"""

from __future__ import annotations

import numpy as np
from scipy.special import expit

from aerorom.rom.features import BASE_INPUTS, LIFT_FEATURE

RAW_FEATURES = (*BASE_INPUTS, LIFT_FEATURE)
LOG_RE_POSITION = RAW_FEATURES.index("log_re")


def _silu(h: np.ndarray) -> np.ndarray:
    return np.multiply(h, expit(h), out=h)


def _softplus(h: np.ndarray) -> np.ndarray:
    return np.logaddexp(0.0, h, out=h)


def _relu(h: np.ndarray) -> np.ndarray:
    return np.maximum(h, 0.0, out=h)


# Activations on float64 arrays: plain ufuncs where one exists (a Python wrapper costs ~0.1 us per layer on the
# single-query path), otherwise in-place module functions (so a model pickles); must match network.ACTIVATIONS.
NUMPY_ACTIVATIONS = {"tanh": np.tanh, "sigmoid": expit, "silu": _silu, "softplus": _softplus, "relu": _relu}


def _branch_affines(state: dict[str, np.ndarray], prefix: str) -> list[tuple[np.ndarray, np.ndarray]]:
    """Linear layers of one ``nn.Sequential`` branch in order, read from state keys ``<prefix>.<i>.weight``."""
    indices = sorted(
        {int(key.split(".")[1]) for key in state if key.startswith(prefix + ".") and key.endswith(".weight")}
    )
    if not indices:
        raise ValueError(f"model state has no layers for branch '{prefix}'")
    return [
        (
            np.asarray(state[f"{prefix}.{i}.weight"], dtype=np.float64),
            np.asarray(state[f"{prefix}.{i}.bias"], dtype=np.float64),
        )
        for i in indices
    ]


def _fold(
    affines: list[tuple[np.ndarray, np.ndarray]],
    depth: int,
    columns: list[int],
    positions: np.ndarray,
    n_features: int,
    feature_mean: np.ndarray,
    feature_std: np.ndarray,
    target_mean: float,
    target_std: float,
    re_column: int | None,
):
    """One branch as [(W, b)] on raw features; an activation follows each map except the last.

    With ``re_column`` the last map yields ``(f, g)`` such that the residual is ``f + ln(Re) * g`` (raw units).
    """
    w0, b0 = affines[0]
    scaled = w0 / feature_std[columns]
    wide = np.zeros((w0.shape[0], n_features))
    wide[:, positions[columns]] = scaled
    maps = [(wide, b0 - scaled @ feature_mean[columns])] + list(affines[1:])
    activated, chain = maps[:depth], maps[depth:]
    w_out, b_out = chain[0]
    for w, b in chain[1:]:  # identity layers and the output layer multiply out into one map
        w_out, b_out = w @ w_out, w @ b_out + b
    if re_column is None:
        return activated + [(w_out * target_std, b_out * target_std + target_mean)]
    # standardised z = (ln Re - m)/s:  f + z*g  ==  (f - m/s*g) + ln Re * (g/s)
    shift, scale = feature_mean[re_column] / feature_std[re_column], target_std / feature_std[re_column]
    w_f, b_f = (w_out[0] - shift * w_out[1]) * target_std, (b_out[0] - shift * b_out[1]) * target_std + target_mean
    return activated + [(np.vstack([w_f, w_out[1] * scale]), np.array([b_f, b_out[1] * scale]))]


def _block_diag(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.zeros((a.shape[0] + b.shape[0], a.shape[1] + b.shape[1]))
    out[: a.shape[0], : a.shape[1]] = a
    out[a.shape[0] :, a.shape[1] :] = b
    return out


def _tanh_as_sigmoid(layers: list[tuple[np.ndarray, np.ndarray]]) -> list[tuple[np.ndarray, np.ndarray]]:
    """The same maps with every tanh replaced by the logistic sigmoid, using ``tanh(z) = 2*sigmoid(2z) - 1``.

    The factor 2 goes into each hidden layer's weights and the affine ``2s - 1`` into the next layer's, so the
    outputs are equal (to rounding). Why: SciPy's ``expit`` costs ~1.0 us on 65 values, ``np.tanh`` ~1.6 us.
    """
    out = []
    for i, (w, b) in enumerate(layers):
        if i > 0:  # this map reads 2*s - 1 instead of tanh
            w, b = 2.0 * w, b - w.sum(axis=1)
        if i < len(layers) - 1:  # this map feeds a tanh: pre-scale by 2
            w, b = 2.0 * w, 2.0 * b
        out.append((w, b))
    return out


# Pre-activation of the extra "bias neuron" that carries a constant through each hidden layer, so every layer is
# a single mat-vec with no separate bias add (NumPy call overhead dominates at this size).
BIAS_NEURON_INPUT = 40.0


class NumpyForward:
    """Raw features in ``RAW_FEATURES`` order -> (CL residual, CD residual), float64.

    The raw layout is fixed (features a model does not use get zero weights), so callers never re-order inputs.
    Each layer ``i`` is stored as one augmented matrix ``[W | b/v]`` whose input ends with the constant ``v``
    (1 for the raw features, ``act(BIAS_NEURON_INPUT)`` after an activation).
    """

    def __init__(
        self,
        state: dict[str, np.ndarray],
        scalers: dict,
        lift_columns: list[int],
        drag_columns: list[int],
        depth: int,
        activation: str,
        re_column: int | None = None,
    ):
        if depth > 0 and activation not in NUMPY_ACTIVATIONS:
            raise ValueError(
                f"activation '{activation}' has no NumPy implementation; choose from {sorted(NUMPY_ACTIVATIONS)}"
            )
        mean, std = np.asarray(scalers["feature_mean"], float), np.asarray(scalers["feature_std"], float)
        t_mean, t_std = scalers["target_mean"], scalers["target_std"]
        positions = np.array([RAW_FEATURES.index(name) for name in scalers["feature_names"]])
        n = len(RAW_FEATURES)
        lift = _fold(
            _branch_affines(state, "lift"), depth, lift_columns, positions, n, mean, std, t_mean[0], t_std[0], re_column
        )
        drag = _fold(
            _branch_affines(state, "drag"), depth, drag_columns, positions, n, mean, std, t_mean[1], t_std[1], re_column
        )
        self.re_linear = re_column is not None
        layers = [(np.vstack([lift[0][0], drag[0][0]]), np.concatenate([lift[0][1], drag[0][1]]))]
        for (wl, bl), (wd, bd) in zip(lift[1:], drag[1:]):
            layers.append((_block_diag(wl, wd), np.concatenate([bl, bd])))
        if activation == "tanh" and depth > 0:
            layers, activation = _tanh_as_sigmoid(layers), "sigmoid"
        self.activation = NUMPY_ACTIVATIONS.get(activation)
        carried = float(self.activation(np.array([BIAS_NEURON_INPUT]))[0]) if depth > 0 else 1.0
        self.augmented = []
        for i, (w, b) in enumerate(layers):
            v = 1.0 if i == 0 else carried  # the constant at the end of this layer's input
            aug = np.column_stack([w, b / v])
            if i < len(layers) - 1:  # hidden layer: add the bias neuron that outputs `carried`
                row = np.zeros(aug.shape[1])
                row[-1] = BIAS_NEURON_INPUT / v
                aug = np.vstack([aug, row])
            self.augmented.append(np.ascontiguousarray(aug))
        self._transposed = [np.ascontiguousarray(w.T) for w in self.augmented]
        self._hidden, self._last = tuple(self.augmented[:-1]), self.augmented[-1]
        self.n_features = n

    def batch(self, features: np.ndarray) -> np.ndarray:
        """(N, F) raw features -> (N, 2) residuals."""
        h = np.column_stack([features, np.ones(len(features))])
        for wt in self._transposed[:-1]:
            h = self.activation(h @ wt)
        out = h @ self._transposed[-1]
        if self.re_linear:  # columns (f_cl, g_cl, f_cd, g_cd)
            return out[:, 0::2] + features[:, LOG_RE_POSITION, None] * out[:, 1::2]
        return out

    def single(self, x: np.ndarray, log_re: float) -> tuple[float, float]:
        """One query: ``x`` is the raw feature vector with a trailing 1.0 (length F + 1); ``log_re`` is ``x[2]``.

        ``ndarray.dot`` (the method) costs ~0.4 us less per call than ``np.dot`` at this size; with ~6 NumPy calls
        per query that call overhead is most of the latency.
        """
        act, hidden = self.activation, self._hidden
        if len(hidden) == 2:  # the source design, unrolled: the loop below costs ~0.3 us more
            x = act(hidden[1].dot(act(hidden[0].dot(x))))
        else:
            for w in hidden:
                x = act(w.dot(x))
        if self.re_linear:
            f_cl, g_cl, f_cd, g_cd = self._last.dot(x).tolist()
            return f_cl + log_re * g_cl, f_cd + log_re * g_cd
        r_cl, r_cd = self._last.dot(x).tolist()
        return r_cl, r_cd
