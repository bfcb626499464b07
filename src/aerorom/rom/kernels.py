"""The single query as one compiled kernel (numba): the control loop's path, 1.5-5 us instead of 6-13 us in NumPy.

A NumPy evaluation of one query is call overhead, not arithmetic: ~0.5 us per product or activation, two per layer
and branch. Here the whole network of every member and branch runs in one call: each map is an outer-product
accumulation over contiguous columns (vectorised by LLVM), each activation a pass over the layer's values.

``tanh`` is evaluated here by a branch-free formula (below) rather than libm's scalar ``tanh`` (~20 ns a value in a
compiled loop; a 64 x 3 two-branch network has 390 of them): ``expm1`` of ``-2|x| / 256`` by its Taylor series,
then eight doublings ``expm1(2y) = expm1(y) * (2 + expm1(y))``, then ``tanh|x| = -e / (2 + e)``; relative error
< 1e-15 over all floats (tests/rom/test_kernels.py), so the kernel matches the batch path to ~1e-15. The other
activations call libm's ``exp``/``log1p`` (exact to an ulp; no deployed model uses them).

Compiled with two fast-math flags only: contraction (FMA) and reassociation (so a dot product vectorises; without
it each output waited on a chain of scalar adds, ~4x slower), never the flags that assume no NaN or infinity; and
with NumPy's error model (a float division by zero gives inf, as in NumPy, instead of a checked branch that stops
vectorisation). So the sums' order is the compiler's: equal to the batch path to ~1e-15, not bit for bit. Explicit
signature: the machine code is compiled (or loaded from ``cache=True``'s cache beside this file) at import, never
on a first query.

``coefficients`` is the whole single query of a model or seed ensemble in that same call: the physics baseline
(thin-airfoil lift, drag polar), the networks, the residuals applied (CD multiplicative with a positivity floor or
additive) and the members' mean. In Python those steps cost ~0.9 us beside the networks' 1.5-3 us.

Everything enters as one flat float64 vector per model or ensemble (``pack``): the model header (``MODEL_HEADER``
values: the baseline's nine parameters, the positive-drag flag and CD floor; zeros until ``with_model``), the
network header (``HEADER`` values: nets, depth, width, n_out, activation code), then net by net (a *net* is one
branch of one member: lift of member 0, drag of member 0, lift of member 1, ...), each padded to the common width
with zeros:

    first map   (depth >= 1)  W^T (4, width), b (width)        (vectorised over the outputs)
    hidden maps (depth - 1)   W (width, width), b (width)      (a vectorised dot product per output)
    output map                W (n_out, width or 4), b (n_out)  n_out 2: the residual is f + ln(Re) * g
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numba import njit

#: The activations the kernel evaluates, by code (``NumpyForward``'s names).
ACTIVATION_CODES = {"tanh": 0, "sigmoid": 1, "silu": 2, "softplus": 3, "relu": 4}
N_RAW = 4  # raw features: alpha_deg, camber, ln Re, CL_phys (forward.RAW_FEATURES)
LOG_RE = 2  # position of ln Re among them
MODEL_HEADER = 11  # the flat vector starts with: a0, a1, b0, b1, g0, g1, g2, k0, k1, positive drag (0/1), CD floor
HEADER = 5  # then: nets, depth, width, n_out, activation code
_DEG = math.pi / 180.0  # as rom.baseline's, so the baseline here is the same arithmetic

# |x| beyond which tanh(x) is +-1.0 in float64 (1 - tanh(20) = 8.5e-18 < half an ulp of 1)
_TANH_SATURATION = 20.0
_OPTIONS: dict[str, Any] = {"nogil": True, "cache": True, "error_model": "numpy", "fastmath": {"contract", "reassoc"}}


@njit(inline="always", **_OPTIONS)
def tanh(x: float) -> float:
    """tanh(x) in float64 to < 1e-15 relative, branch-free (vectorises). See the module docstring."""
    y = min(abs(x), _TANH_SATURATION) * (-2.0 / 256.0)  # in [-0.157, 0]: 11 Taylor terms reach 3e-18
    p = 2.505210838544172e-08  # 1/11!, then Horner down to 1/1!
    p = p * y + 2.755731922398589e-07
    p = p * y + 2.7557319223985893e-06
    p = p * y + 2.48015873015873e-05
    p = p * y + 0.0001984126984126984
    p = p * y + 0.001388888888888889
    p = p * y + 0.008333333333333333
    p = p * y + 0.041666666666666664
    p = p * y + 0.16666666666666666
    p = p * y + 0.5
    e = (p * y + 1.0) * y  # expm1(y)
    e = e * (2.0 + e)  # eight doublings: expm1(256 y) = expm1(-2|x|); each keeps the relative error
    e = e * (2.0 + e)
    e = e * (2.0 + e)
    e = e * (2.0 + e)
    e = e * (2.0 + e)
    e = e * (2.0 + e)
    e = e * (2.0 + e)
    e = e * (2.0 + e)
    return math.copysign(e / (-2.0 - e), x)


@njit(inline="always", **_OPTIONS)
def _activate(values: np.ndarray, n: int, code: int) -> None:
    if code == 0:
        for j in range(n):
            values[j] = tanh(values[j])
    elif code == 1:
        for j in range(n):
            values[j] = 1.0 / (1.0 + math.exp(-values[j]))
    elif code == 2:
        for j in range(n):
            values[j] = values[j] / (1.0 + math.exp(-values[j]))
    elif code == 3:  # log(1 + e^x) without overflow
        for j in range(n):
            v = values[j]
            values[j] = max(v, 0.0) + math.log1p(math.exp(-abs(v)))
    else:
        for j in range(n):
            values[j] = max(values[j], 0.0)


@njit(inline="always", **_OPTIONS)
def _dot(w: np.ndarray, a: np.ndarray, n: int) -> float:
    """sum(w[:n] * a[:n]), reassociated so it vectorises (the order of the sum is the compiler's)."""
    s = 0.0
    for i in range(n):
        s += w[i] * a[i]
    return s


@njit(inline="always", **_OPTIONS)
def _networks(flat: np.ndarray, x0: float, x1: float, x2: float, x3: float, out: np.ndarray) -> None:
    """``out[n]`` = residual of net ``n`` at raw features ``(x0, x1, x2, x3)`` (``pack``'s layout)."""
    q = MODEL_HEADER
    nets, depth, width, n_out, act = (
        int(flat[q]),
        int(flat[q + 1]),
        int(flat[q + 2]),
        int(flat[q + 3]),
        int(flat[q + 4]),
    )
    h = max(width, N_RAW)
    a = np.empty(h)  # a layer's activations (depth 0: the raw features)
    t = np.empty(h)  # the next layer's pre-activations
    p = MODEL_HEADER + HEADER
    # every read goes through a view indexed by loop counters, which numba knows to be non-negative: an index
    # like p + j would get a negative-index check per element and no vectorisation (measured 10x slower)
    for n in range(nets):
        if depth == 0:
            a[0], a[1], a[2], a[3] = x0, x1, x2, x3  # width 0: the output map reads the raw features
            n_in = N_RAW
        else:
            w = flat[p : p + N_RAW * width].reshape((N_RAW, width))
            b = flat[p + N_RAW * width : p + (N_RAW + 1) * width]
            for j in range(width):
                a[j] = b[j] + x0 * w[0, j] + x1 * w[1, j] + x2 * w[2, j] + x3 * w[3, j]
            _activate(a, width, act)
            p += (N_RAW + 1) * width
            for _ in range(depth - 1):
                w = flat[p : p + width * width].reshape((width, width))
                b = flat[p + width * width : p + (width + 1) * width]
                for j in range(width):
                    t[j] = b[j] + _dot(w[j], a, width)
                for j in range(width):
                    a[j] = t[j]
                _activate(a, width, act)
                p += (width + 1) * width
            n_in = width
        w = flat[p : p + n_out * n_in].reshape((n_out, n_in))
        b = flat[p + n_out * n_in : p + n_out * (n_in + 1)]
        value = b[0] + _dot(w[0], a, n_in)
        if n_out == 2:  # f + ln(Re) * g
            value += x2 * (b[1] + _dot(w[1], a, n_in))
        out[n] = value
        p += n_out * (n_in + 1)


@njit("void(f8[::1], f8, f8, f8, f8, f8[::1])", **_OPTIONS)
def residuals(flat: np.ndarray, x0: float, x1: float, x2: float, x3: float, out: np.ndarray) -> None:
    """``out[n]`` = residual of net ``n`` (member-major: lift_0, drag_0, lift_1, ...) at raw features ``(x0, x1,
    x2, x3)`` = (alpha [deg], camber [-], ln Re, CL_phys). The sizes come from the vector's header, not as
    arguments: each argument costs ~40 ns of the call."""
    _networks(flat, x0, x1, x2, x3, out)


@njit("void(f8[::1], f8, f8, f8, f8[::1])", **_OPTIONS)
def coefficients(flat: np.ndarray, alpha_deg: float, camber: float, re: float, out: np.ndarray) -> None:
    """``out[0], out[1]`` = the members' mean (CL, CD) at ``alpha_deg`` [deg], ``camber`` [-], ``re`` [-]:
    physics baseline + residual, for a vector with its model header set (``with_model``). ``out`` holds one value
    per net (scratch for the residuals)."""
    log_re = math.log(re)
    cl = (flat[0] + flat[1] * camber) * (alpha_deg * _DEG - (flat[2] + flat[3] * camber))
    cd = flat[4] + flat[5] * camber + flat[6] * log_re + (flat[7] + flat[8] * camber) * cl * cl
    _networks(flat, alpha_deg, camber, log_re, cl, out)
    nets = int(flat[MODEL_HEADER])
    r_cl, r_cd = 0.0, 0.0
    if flat[9] != 0.0:  # CD = max(CD_phys, floor) * exp(r): the members' mean of exp(r)
        for n in range(0, nets, 2):
            r_cl += out[n]
            r_cd += math.exp(out[n + 1])
        members = nets // 2
        out[0] = cl + r_cl / members
        out[1] = max(cd, flat[10]) * (r_cd / members)
    else:
        for n in range(0, nets, 2):
            r_cl += out[n]
            r_cd += out[n + 1]
        members = nets // 2
        out[0] = cl + r_cl / members
        out[1] = cd + r_cd / members


def pack(
    nets: Sequence[Sequence[tuple[np.ndarray, np.ndarray]]], depth: int, n_out: int, activation: str
) -> tuple[np.ndarray, int]:
    """(flat weights, width) of ``nets``, each a list of ``(W, b)`` float64 maps on the raw features (``depth``
    activated maps, then the output map with 1 or ``n_out`` rows; fewer rows are zero-padded: a model without
    ln-Re coupling in a stack with one has g = 0)."""
    width = max((w.shape[0] for net in nets for w, _ in net[:depth]), default=0)
    code = ACTIVATION_CODES[activation] if depth else 0
    parts: list[np.ndarray] = [np.zeros(MODEL_HEADER), np.array([len(nets), depth, width, n_out, code], dtype=float)]
    for net in nets:
        n_in = N_RAW
        for i, (w, b) in enumerate(net[:depth]):
            wide = np.zeros((width, n_in))  # narrower nets: zero rows (their activation feeds nothing) ...
            wide[: w.shape[0], : w.shape[1]] = w  # ... and zero columns for the padded inputs
            bias = np.zeros(width)
            bias[: b.shape[0]] = b
            parts += [(wide.T if i == 0 else wide).ravel(), bias]
            n_in = width
        w, b = net[depth]
        out = np.zeros((n_out, n_in))
        out[: w.shape[0], : w.shape[1]] = w
        bias = np.zeros(n_out)
        bias[: b.shape[0]] = b
        parts += [out.ravel(), bias]
    return np.ascontiguousarray(np.concatenate(parts), dtype=np.float64), width


def with_model(flat: np.ndarray, physics_params: Sequence[float], positive_drag: bool, cd_floor: float) -> np.ndarray:
    """A copy of ``pack``'s vector with its model header set: the baseline's nine parameters (``PhysicsBaseline.
    scalar_params``), whether CD is multiplicative with a floor, and that floor (``features.CD_FLOOR``)."""
    params = [float(v) for v in physics_params]
    if len(params) != 9:
        raise ValueError(f"the physics baseline has nine parameters, got {len(params)}")
    out = flat.copy()
    out[:MODEL_HEADER] = [*params, 1.0 if positive_drag else 0.0, float(cd_floor)]
    return out
