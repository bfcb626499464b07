"""The single query as one compiled kernel (numba): the control loop's path, 1-3 us instead of 6-13 us in NumPy;
and a batch chunk's three calls (features and physics, the register-tiled network, residuals and mean).

A NumPy evaluation of one query is call overhead, not arithmetic: ~0.5 us per product or activation, two per layer
and branch. Here the whole network of every member and branch runs in one call: the first map is an outer-product
accumulation over contiguous columns (vectorised by LLVM), each hidden map a register-blocked pass over its inputs
(``_hidden_map``: a 48 x 48 map in ~0.18 us against ~0.3 as one dot product per output), each activation a pass
over the layer's values.

``tanh`` is evaluated here by a branch-free formula (below) rather than libm's scalar ``tanh`` (~20 ns a value in a
compiled loop; a 64 x 3 two-branch network has 390 of them): ``y = -2|x|`` split as ``k ln 2 + r`` (Cody and
Waite), ``expm1(r)`` by its Taylor series in Estrin's form, ``expm1(y) = 2**k expm1(r) + (2**k - 1)`` with
``2**k`` written into the exponent bits, then ``tanh|x| = -e / (2 + e)``; relative error < 1e-15 over all floats
(tests/rom/test_kernels.py), so the kernel matches the batch path to ~1e-15. It replaced eight doublings of
``expm1(y / 256)``: ~3.3 ns a value -> ~2.3 ns (48 values: 161 -> 110 ns), as its dependency chain is half as long.
A float32 batch uses :func:`tanh_f4` instead, a rational function in float32 arithmetic (< 3e-7 relative). The
other activations call libm's ``exp``/``log1p`` (exact to an ulp; no deployed model uses them).

Compiled with two fast-math flags only: contraction (FMA) and reassociation (so a dot product vectorises; without
it each output waited on a chain of scalar adds, ~4x slower), never the flags that assume no NaN or infinity; the
activations' pass with contraction only (reassociation could cancel tanh's rounding constant). NumPy's error model
(a float division by zero gives inf, as in NumPy, instead of a checked branch that stops vectorisation). So the
sums' order is the compiler's: equal to the batch path to ~1e-15, not bit for bit. Explicit signature: the machine
code is compiled (or loaded from ``cache=True``'s cache beside this file) at import, never on a first query.

``coefficients`` is the whole single query of a model or seed ensemble in that same call: the physics baseline
(thin-airfoil lift, drag polar), the networks, the residuals applied (CD multiplicative with a positivity floor or
additive) and the members' mean, returned as a tuple. In Python those steps cost ~0.9 us beside the networks'
1-2.5 us. :class:`Point` binds it to one model's vector and calls numba's compiled entry point directly: the
dispatcher's argument typing (~0.2 us) and a method reading an output buffer back (~0.5 us) were a quarter of a
query.

``batch_inputs``, ``batch_maps`` and ``batch_outputs`` are a batch chunk's work (``forward.StackedForward``):
features and physics; every member's network on tiles of 24 (float32) or 12 (float64) queries, with the weights
packed by ``pack_batch``; residuals and the members' mean: three GIL-free calls.

Everything enters as one flat float64 vector per model or ensemble (``pack``): the model header (``MODEL_HEADER``
values: the baseline's nine parameters, the positive-drag flag and CD floor; zeros until ``with_model``), the
network header (``HEADER`` values: nets, depth, width, n_out, activation code), then net by net (a *net* is one
branch of one member: lift of member 0, drag of member 0, lift of member 1, ...), each padded with zeros to the
common width rounded up to whole panels of ``PANEL`` neurons:

    first map   (depth >= 1)  W^T (4, width), b (width)          (vectorised over the outputs)
    hidden maps (depth - 1)   width / PANEL panels, each         (``_hidden_map``: registers hold a pass's outputs)
                              b (PANEL), then W^T (width, PANEL)
    output map                W (n_out, width or 4), b (n_out)    n_out 2: the residual is f + ln(Re) * g
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic, overload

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
# the activations' pass: contraction only, since reassociation may cancel tanh's rounding constant and split ln 2
_ELEMENTWISE: dict[str, Any] = {**_OPTIONS, "fastmath": {"contract"}}
_SHIFTER = 6755399441055744.0  # 1.5 * 2**52: adding it rounds to an integer, which then sits in the low bits
_INV_LN2 = 1.4426950408889634
_LN2_HI = 0.6931471803691238  # ln 2 in two parts: k * _LN2_HI is exact for |k| < 2**20 (Cody and Waite)
_LN2_LO = 1.9082149292705877e-10


def _power_of_two(float_type, int_bits: int, mantissa_bits: int, bias: int) -> Any:
    """An intrinsic: ``2**k`` from ``shifted = y + 1.5 * 2**mantissa_bits`` (whose low bits hold the integer
    ``k = round(y)``), by adding the exponent bias to those bits and shifting them into the exponent field.
    Integer adds and shifts on the float's own bits vectorise; numba has no scalar bit view for them."""
    ir_float = ir.DoubleType() if int_bits == 64 else ir.FloatType()
    ir_int = ir.IntType(int_bits)

    def typer(typingctx, shifted):
        def codegen(context, builder, signature, args):
            bits = builder.add(builder.bitcast(args[0], ir_int), ir.Constant(ir_int, bias))
            return builder.bitcast(builder.shl(bits, ir.Constant(ir_int, mantissa_bits)), ir_float)

        return float_type(float_type), codegen

    return intrinsic(typer)


_pow2_f8 = _power_of_two(types.float64, 64, 52, 1023)


@njit(inline="always", **_ELEMENTWISE)
def tanh(x: float) -> float:
    """tanh(x) in float64 to < 1e-15 relative, branch-free (vectorises). See the module docstring."""
    y = min(abs(x), _TANH_SATURATION) * -2.0  # tanh|x| = -expm1(y) / (2 + expm1(y)), y in [-40, 0]
    shifted = y * _INV_LN2 + _SHIFTER
    k = shifted - _SHIFTER  # round(y / ln 2), an integer in [-58, 0]
    scale = _pow2_f8(shifted)  # 2**k: k + bias into the exponent field
    r = (y - k * _LN2_HI) - k * _LN2_LO  # y = k ln 2 + r, |r| <= ln 2 / 2
    # expm1(r) by its Taylor series to r**13 (next term < 4e-18), in Estrin's form (short dependency chains)
    r2 = r * r
    r4 = r2 * r2
    tail = (
        (0.16666666666666666 + r * 0.041666666666666664)  # 1/3!, 1/4!
        + r2 * (0.008333333333333333 + r * 0.001388888888888889)  # 1/5!, 1/6!
        + r4
        * (
            (0.0001984126984126984 + r * 2.48015873015873e-05)  # 1/7!, 1/8!
            + r2 * (2.7557319223985893e-06 + r * 2.755731922398589e-07)  # 1/9!, 1/10!
            + r4 * ((2.505210838544172e-08 + r * 2.08767569878681e-09) + r2 * 1.6059043836821613e-10)  # to 1/13!
        )
    )
    em = r + r2 * (0.5 + r * tail)
    e = scale * em + (scale - 1.0)  # expm1(y) = 2**k expm1(r) + (2**k - 1): no cancellation for any k
    return math.copysign(e / (-2.0 - e), x)


# float32 tanh: x P(x^2) / Q(x^2) on x clamped to +-_TANH_SATURATION_F4, P of degree 7 and Q of degree 3 in x^2.
# The coefficients are this project's own fit (Lawson-reweighted linearised least squares for the smallest
# maximum relative error on [0, 9.5], the variable scaled to [0, 1] for conditioning): 1.5e-9 relative in exact
# arithmetic, 3.8e-8 with the coefficients rounded to float32, < 3e-7 evaluated in float32 (the test's bound is
# 4e-7; NumPy's float32 tanh is 1.1e-7). It is odd by construction and exact (P0 = Q0 = 1) for tiny x. Ten
# multiply-adds and a division: ~2.5x faster than the expm1 form it replaced (float64's method, ~13 cycles per
# 8 values here), the largest cost beside the maps in a float32 batch. The result is clamped to [-1, 1].
_F4 = np.float32  # float32 constants: a Python float in a float32 expression would promote it to float64
# the input clamp: tanh(x) rounds to 1 in float32 beyond 9.5 (1 - tanh(9.5) = 1.1e-8 < half an ulp of 1), where
# the rational, past its fitted range, rises through 1 (to 1 + 7e-7 at 10.5): clamped there, the output is exactly
# +-1 for every |x| >= 10.5 and within 4e-8 of tanh between
_TANH_SATURATION_F4 = _F4(10.5)
_ONE_F4 = _F4(1.0)
_TANH_P_F4 = tuple(
    _F4(c)
    for c in (
        1.0, 0.13163923041072134, 0.0031949129091074636, 1.2177596536602818e-05, -2.5138825723422552e-08,
        8.53832901801646e-11, -2.4303900197138533e-13, 3.7059482060328896e-16,
    )
)  # fmt: skip
_TANH_Q_F4 = tuple(_F4(c) for c in (1.0, 0.46497254885978445, 0.02485245415151298, 0.00026822434065180295))


@njit(inline="always", **_ELEMENTWISE)
def tanh_f4(x):
    """tanh of a float32 in float32 arithmetic (8 lanes a vector), < 3e-7 relative: a rational function, see
    above."""
    p0, p1, p2, p3, p4, p5, p6, p7 = _TANH_P_F4
    q0, q1, q2, q3 = _TANH_Q_F4
    y = min(max(x, -_TANH_SATURATION_F4), _TANH_SATURATION_F4)
    s = y * y
    p = ((((((p7 * s + p6) * s + p5) * s + p4) * s + p3) * s + p2) * s + p1) * s + p0
    q = ((q3 * s + q2) * s + q1) * s + q0
    return min(max(y * p / q, -_ONE_F4), _ONE_F4)


def _tanh_of(x):  # pragma: no cover - a typing stub; the overload below is what compiled code calls
    raise NotImplementedError


@overload(_tanh_of, inline="always")
def _tanh_of_type(x):
    """:func:`tanh_f4` for a float32, :func:`tanh` for a float64: one activation pass serves both batch dtypes."""
    return (lambda x: tanh_f4(x)) if x == types.float32 else (lambda x: tanh(x))


@njit(**_ELEMENTWISE)
def _activate(values: np.ndarray, n: int, code: int) -> None:
    """``values[:n]`` = activation ``code`` of them, in place, in the array's dtype (float64 or float32)."""
    if code == 0:
        for j in range(n):
            values[j] = _tanh_of(values[j])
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


# ------------------------------------------------------------------------------------------------ hidden maps
# A hidden map t = b + W a (width x width) in panels of PANEL outputs: each panel is its PANEL biases, then for
# every input i the PANEL weights W[j0 : j0 + PANEL, i] (pack's layout). A group of up to GROUP_MAX panels runs as
# one pass over the inputs with its outputs in vector registers (GROUP_MAX * PANEL / VECTOR_LANES of them): per
# input one broadcast and one fused multiply-add per register, nothing stored until the end. LLVM does not find
# this itself: numba's arrays may alias, so a loop over outputs reloads and stores them at every input, and the
# dot-product form pays a horizontal sum per output (48 x 48: ~0.3 us; this: ~0.18, FMA-bound on this machine).
PANEL = 8  # outputs per panel; widths are padded to a multiple of it (zero rows and columns)
VECTOR_LANES = 4  # float64 lanes of a 256-bit register (AVX2); narrower machines split each vector op in two
GROUP_MAX = 6  # panels per pass: 12 accumulators + the broadcast input + a loaded weight in 16 registers


def _panel_group(panels: int):
    """The compiled pass over ``panels`` consecutive panels: ``(w, w0, a, t, t0, n_in)`` sets
    ``t[t0 : t0 + PANEL * panels]`` from the panels starting at ``w[w0]`` and inputs ``a[:n_in]``. Written as LLVM
    IR (numba intrinsic) because it needs vector-typed accumulators."""
    n_vectors = panels * PANEL // VECTOR_LANES

    @intrinsic
    def group(typingctx, w, w0, a, t, t0, n_in):
        def codegen(context, builder, signature, args):
            w_arr, w0_v, a_arr, t_arr, t0_v, n_v = args
            index = n_v.type
            vec = ir.VectorType(ir.DoubleType(), VECTOR_LANES)
            # llvm.fmuladd: one fused instruction where the CPU has FMA, a multiply and an add where it has not
            fmuladd = cgutils.get_or_insert_function(
                builder.module, ir.FunctionType(vec, [vec, vec, vec]), f"llvm.fmuladd.v{VECTOR_LANES}f64"
            )
            w_ptr = context.make_array(signature.args[0])(context, builder, w_arr).data
            a_ptr = context.make_array(signature.args[2])(context, builder, a_arr).data
            t_ptr = context.make_array(signature.args[3])(context, builder, t_arr).data

            def const(v: int):
                return ir.Constant(index, v)

            def load_vector(ptr):
                return builder.load(builder.bitcast(ptr, vec.as_pointer()), align=8)

            panel_size = builder.mul(builder.add(n_v, const(1)), const(PANEL))
            starts = [builder.gep(w_ptr, [builder.add(w0_v, builder.mul(panel_size, const(k)))]) for k in range(panels)]
            lanes = [divmod(v * VECTOR_LANES, PANEL) for v in range(n_vectors)]  # (panel, offset) of each register
            accumulators = []  # stack slots: LLVM promotes them to registers
            for k, offset in lanes:
                slot = cgutils.alloca_once(builder, vec)
                builder.store(load_vector(builder.gep(starts[k], [const(offset)])), slot)  # the biases
                accumulators.append(slot)
            splat_mask = ir.Constant(ir.VectorType(ir.IntType(32), VECTOR_LANES), [0] * VECTOR_LANES)
            with cgutils.for_range(builder, n_v) as loop:
                a_i = builder.load(builder.gep(a_ptr, [loop.index]))
                a_vec = builder.insert_element(ir.Constant(vec, ir.Undefined), a_i, ir.Constant(ir.IntType(32), 0))
                a_vec = builder.shuffle_vector(a_vec, ir.Constant(vec, ir.Undefined), splat_mask)
                row = builder.mul(builder.add(loop.index, const(1)), const(PANEL))  # row 0 holds the biases
                for slot, (k, offset) in zip(accumulators, lanes):
                    weights = load_vector(builder.gep(starts[k], [builder.add(row, const(offset))]))
                    builder.store(builder.call(fmuladd, [weights, a_vec, builder.load(slot)]), slot)
            for v, slot in enumerate(accumulators):
                target = builder.gep(t_ptr, [builder.add(t0_v, const(v * VECTOR_LANES))])
                builder.store(builder.load(slot), builder.bitcast(target, vec.as_pointer()), align=8)
            return context.get_dummy_value()

        return types.void(w, w0, a, t, t0, n_in), codegen

    return group


_GROUP_6, _GROUP_4, _GROUP_2, _GROUP_1 = (_panel_group(g) for g in (6, 4, 2, 1))


@njit(inline="always", **_OPTIONS)
def _hidden_map(flat: np.ndarray, p: int, a: np.ndarray, t: np.ndarray, width: int) -> None:
    """``t[:width]`` = the hidden map at ``flat[p:]`` (panels) of ``a[:width]``: as many passes of ``GROUP_MAX``
    panels as fit, then the rest in a pass of 4, 2 or 1."""
    panel_size = (width + 1) * PANEL
    done, panels = 0, width // PANEL
    while done < panels:
        left, w0, t0 = panels - done, p + done * panel_size, done * PANEL
        if left >= 6:
            _GROUP_6(flat, w0, a, t, t0, width)
            done += 6
        elif left >= 4:
            _GROUP_4(flat, w0, a, t, t0, width)
            done += 4
        elif left >= 2:
            _GROUP_2(flat, w0, a, t, t0, width)
            done += 2
        else:
            _GROUP_1(flat, w0, a, t, t0, width)
            done += 1


@njit(inline="always", **_OPTIONS)
def _networks(
    flat: np.ndarray, x0: float, x1: float, x2: float, x3: float, out: np.ndarray, a: np.ndarray, t: np.ndarray
) -> None:
    """``out[n]`` = residual of net ``n`` at raw features ``(x0, x1, x2, x3)`` (``pack``'s layout); ``a`` and ``t``
    are scratch of ``_scratch_width`` values each (a layer's activations, the next layer's pre-activations)."""
    q = MODEL_HEADER
    nets, depth, width, n_out, act = (
        int(flat[q]),
        int(flat[q + 1]),
        int(flat[q + 2]),
        int(flat[q + 3]),
        int(flat[q + 4]),
    )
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
                _hidden_map(flat, p, a, t, width)
                _activate(t, width, act)
                a, t = t, a  # the new activations are the next map's input
                p += (width + 1) * width
            n_in = width
        w = flat[p : p + n_out * n_in].reshape((n_out, n_in))
        b = flat[p + n_out * n_in : p + n_out * (n_in + 1)]
        value = b[0] + _dot(w[0], a, n_in)
        if n_out == 2:  # f + ln(Re) * g
            value += x2 * (b[1] + _dot(w[1], a, n_in))
        out[n] = value
        p += n_out * (n_in + 1)


@njit(inline="always", **_OPTIONS)
def _scratch_width(flat: np.ndarray) -> int:
    return max(int(flat[MODEL_HEADER + 2]), N_RAW)


@njit(inline="always", **_OPTIONS)
def _baseline(p: np.ndarray, alpha_deg: float, camber: float, log_re: float) -> tuple[float, float]:
    """The physics baseline (thin-airfoil lift, drag polar; ``rom.baseline``) with parameters ``p[:9]``."""
    cl = (p[0] + p[1] * camber) * (alpha_deg * _DEG - (p[2] + p[3] * camber))
    return cl, p[4] + p[5] * camber + p[6] * log_re + (p[7] + p[8] * camber) * cl * cl


@njit("void(f8[::1], f8, f8, f8, f8, f8[::1])", **_OPTIONS)
def residuals(flat: np.ndarray, x0: float, x1: float, x2: float, x3: float, out: np.ndarray) -> None:
    """``out[n]`` = residual of net ``n`` (member-major: lift_0, drag_0, lift_1, ...) at raw features ``(x0, x1,
    x2, x3)`` = (alpha [deg], camber [-], ln Re, CL_phys). The sizes come from the vector's header, not as
    arguments: each argument costs ~40 ns of the call."""
    h = _scratch_width(flat)
    scratch = np.empty(2 * h)
    _networks(flat, x0, x1, x2, x3, out, scratch[:h], scratch[h:])


@njit("UniTuple(f8, 2)(f8[::1], f8, f8, f8)", **_OPTIONS)
def coefficients(flat: np.ndarray, alpha_deg: float, camber: float, re: float) -> tuple[float, float]:
    """The members' mean ``(CL, CD)`` at ``alpha_deg`` [deg], ``camber`` [-], ``re`` [-]: physics baseline +
    residual, for a vector with its model header set (``with_model``). Returned as a tuple, not written into an
    output array: reading an array back costs more than the tuple, and there is no buffer to share between threads.
    Call it through :class:`Point` (no numba dispatch)."""
    log_re = math.log(re)
    cl, cd = _baseline(flat, alpha_deg, camber, log_re)
    nets, h = int(flat[MODEL_HEADER]), _scratch_width(flat)
    scratch = np.empty(nets + 2 * h)  # one allocation: the residuals, then the networks' two scratch rows
    out = scratch[:nets]
    _networks(flat, alpha_deg, camber, log_re, cl, out, scratch[nets : nets + h], scratch[nets + h :])
    r_cl, r_cd = 0.0, 0.0
    members = nets // 2
    if flat[9] != 0.0:  # CD = max(CD_phys, floor) * exp(r): the members' mean of exp(r)
        for n in range(0, nets, 2):
            r_cl += out[n]
            r_cd += math.exp(out[n + 1])
        return cl + r_cl / members, max(cd, flat[10]) * (r_cd / members)
    for n in range(0, nets, 2):
        r_cl += out[n]
        r_cd += out[n + 1]
    return cl + r_cl / members, cd + r_cd / members


def _entry_point(dispatcher):
    """The compiled function of a one-signature kernel, callable without numba's dispatch (its argument typing:
    ~0.2 us a call); the dispatcher itself if this numba does not expose it."""
    try:
        return dispatcher.overloads[dispatcher.signatures[0]].entry_point
    except (AttributeError, IndexError, KeyError):  # pragma: no cover - an older or newer numba's internals
        return dispatcher


_COEFFICIENTS = _entry_point(coefficients)


class Point(functools.partial):
    """``point(alpha_deg, camber, re) -> (CL, CD)``: :func:`coefficients` bound to one model's vector (``with_model``),
    called as a C-level partial of the compiled function (no Python frame, no numba dispatch: ~0.3 us less per
    query than calling the dispatcher from a method). Pickles as its vector."""

    def __new__(cls, flat: np.ndarray):
        return super().__new__(cls, _COEFFICIENTS, np.ascontiguousarray(flat, dtype=np.float64))

    def __reduce__(self):
        return Point, (self.args[0],)

    @property
    def flat(self) -> np.ndarray:
        return self.args[0]


# ------------------------------------------------------------------------------------------------ batch glue
# A batch chunk's work besides its network (features, physics, residuals, the members' mean): ~15 NumPy calls of
# ~1 us each took ~17 % of a chunk on one thread and, holding the GIL between them, cut two threads' speed-up from
# 1.8x to 1.5x. Here it is two GIL-free calls per chunk.
def _array(dtype, ndim: int, readonly: bool = False) -> types.Array:
    """A C-contiguous array type; a read-only one also accepts writable arrays (and a caller's read-only inputs,
    e.g. a DataFrame's columns)."""
    return types.Array(dtype, ndim, "C", readonly=readonly)


def _batch_inputs_signature(x_dtype) -> Any:
    f8_in, f8 = _array(types.float64, 1, True), _array(types.float64, 1)
    return types.void(
        _array(types.float64, 2, True), _array(types.int64, 1, True), f8_in, f8_in, f8_in,
        _array(types.float64, 1, True), _array(x_dtype, 3), f8, _array(types.float64, 3),
    )  # fmt: skip


@njit([_batch_inputs_signature(types.float32), _batch_inputs_signature(types.float64)], **_OPTIONS)
def batch_inputs(
    params: np.ndarray,
    block_baseline: np.ndarray,
    alpha_deg: np.ndarray,
    camber: np.ndarray,
    re: np.ndarray,
    centre: np.ndarray,
    x: np.ndarray,
    log_re: np.ndarray,
    phys: np.ndarray,
) -> None:
    """One chunk's inputs: ``log_re[:n]`` = ln Re; ``phys[b, 0 / 1, :n]`` = baseline ``b``'s (CL, CD) (parameters
    ``params[b]``, ``PhysicsBaseline.scalar_params``); ``x[p, 0:4, :n]`` = the raw features (alpha [deg], camber,
    ln Re, CL_phys of baseline ``block_baseline[p]``) minus ``centre``, in ``x``'s dtype; n = len(alpha_deg)."""
    n = alpha_deg.shape[0]
    for i in range(n):
        log_re[i] = math.log(re[i])
    for b in range(params.shape[0]):
        p, cl_b, cd_b = params[b], phys[b, 0], phys[b, 1]
        for i in range(n):
            cl_b[i], cd_b[i] = _baseline(p, alpha_deg[i], camber[i], log_re[i])
    c0, c1, c2, c3 = centre[0], centre[1], centre[2], centre[3]
    for k in range(x.shape[0]):
        x0, x1, x2, x3, cl_k = x[k, 0], x[k, 1], x[k, 2], x[k, 3], phys[block_baseline[k], 0]
        for i in range(n):
            x0[i] = alpha_deg[i] - c0
            x1[i] = camber[i] - c1
            x2[i] = log_re[i] - c2
            x3[i] = cl_k[i] - c3


# ------------------------------------------------------------------------------------------------ batch maps
# A batch chunk's network: every map of every net on tiles of TILE_VECTORS vectors of queries, with a tile's
# activations in a small buffer that stays in L1 (a layer of width 64 over 24 queries is 6 kB in float32). Each
# map runs in register tiles of TILE_ROWS outputs x TILE_VECTORS vectors of queries: per input one vector load per
# query vector, one broadcast per output and TILE_ROWS x TILE_VECTORS fused multiply-adds (12 accumulators, 4
# broadcasts, 3 loads in 16 registers): a pass over 32 inputs took ~180 cycles here against 192 for the FMAs
# alone at two a cycle. It replaced stacked BLAS matmuls over column blocks, which at these sizes (K <= 65) paid
# ~1 us a call and packing per block of ~100 queries and reached 38 of ~66 GFLOP/s a core on width 32, with the
# activations a separate pass over memory. What is left beside the FMAs is mostly tanh: ~13 cycles per 8 float32
# values, about as much as a width-32 map's multiply-adds.
TILE_ROWS = 4  # outputs per register tile; hidden widths are padded to a multiple of it
TILE_VECTORS = 3  # query vectors per register tile: a tile is 3 x 8 float32 or 3 x 4 float64 queries
BATCH_HEADER = 6  # the batch vector starts with: nets, depth, width, n_out, activation code, queries per tile


def tile_queries(dtype) -> int:
    """Queries per tile of the batch kernel in ``dtype``: ``TILE_VECTORS`` 256-bit vectors."""
    return TILE_VECTORS * 32 // np.dtype(dtype).itemsize


def _tile_map(rows: int):
    """The compiled register tile of ``rows`` outputs: ``(w, w0, a, a0, lda, t, t0, ldt, n_in)`` sets
    ``t[t0 + r * ldt + q]`` (r < rows, q < queries per tile) to ``b[r] + sum_i W[r, i] a[a0 + i * lda + q]`` for
    the panel at ``w[w0]`` (``rows`` biases, then each input's ``rows`` weights). The float type and lanes follow
    the arrays' dtype (float32: 8 lanes, float64: 4)."""

    @intrinsic
    def tile(typingctx, w, w0, a, a0, lda, t, t0, ldt, n_in):
        def codegen(context, builder, signature, args):
            w_arr, w0_v, a_arr, a0_v, lda_v, t_arr, t0_v, ldt_v, n_v = args
            index = n_v.type
            scalar = context.get_value_type(signature.args[0].dtype)
            lanes = 32 // context.get_abi_sizeof(scalar)
            vec = ir.VectorType(scalar, lanes)
            name = f"llvm.fmuladd.v{lanes}{'f32' if lanes == 8 else 'f64'}"
            fmuladd = cgutils.get_or_insert_function(builder.module, ir.FunctionType(vec, [vec, vec, vec]), name)
            w_ptr, a_ptr, t_ptr = (
                context.make_array(signature.args[i])(context, builder, arr).data
                for i, arr in ((0, w_arr), (2, a_arr), (5, t_arr))
            )

            def const(v: int):
                return ir.Constant(index, v)

            splat_mask = ir.Constant(ir.VectorType(ir.IntType(32), lanes), [0] * lanes)

            def splat(value):
                v = builder.insert_element(ir.Constant(vec, ir.Undefined), value, ir.Constant(ir.IntType(32), 0))
                return builder.shuffle_vector(v, ir.Constant(vec, ir.Undefined), splat_mask)

            def vector_at(ptr, offset):
                return builder.bitcast(builder.gep(ptr, [offset]), vec.as_pointer())

            accumulators = []  # [r * TILE_VECTORS + v]: stack slots LLVM promotes to registers
            for r in range(rows):
                bias = splat(builder.load(builder.gep(w_ptr, [builder.add(w0_v, const(r))])))
                for _ in range(TILE_VECTORS):
                    slot = cgutils.alloca_once(builder, vec)
                    builder.store(bias, slot)
                    accumulators.append(slot)
            with cgutils.for_range(builder, n_v) as loop:
                a_i = builder.add(a0_v, builder.mul(loop.index, lda_v))
                inputs = [
                    builder.load(vector_at(a_ptr, builder.add(a_i, const(v * lanes))), align=4)
                    for v in range(TILE_VECTORS)
                ]
                w_i = builder.add(w0_v, builder.mul(builder.add(loop.index, const(1)), const(rows)))
                for r in range(rows):
                    weight = splat(builder.load(builder.gep(w_ptr, [builder.add(w_i, const(r))])))
                    for v in range(TILE_VECTORS):
                        slot = accumulators[r * TILE_VECTORS + v]
                        builder.store(builder.call(fmuladd, [weight, inputs[v], builder.load(slot)]), slot)
            for r in range(rows):
                row = builder.add(t0_v, builder.mul(const(r), ldt_v))
                for v in range(TILE_VECTORS):
                    target = vector_at(t_ptr, builder.add(row, const(v * lanes)))
                    builder.store(builder.load(accumulators[r * TILE_VECTORS + v]), target, align=4)
            return context.get_dummy_value()

        return types.void(w, w0, a, a0, lda, t, t0, ldt, n_in), codegen

    return tile


_TILE_4, _TILE_2, _TILE_1 = (_tile_map(r) for r in (TILE_ROWS, 2, 1))


def _batch_maps_signature(dtype) -> Any:
    return types.void(
        _array(dtype, 1, True), _array(dtype, 3), _array(types.int64, 1, True), _array(dtype, 4), _array(dtype, 2),
    )  # fmt: skip


@njit([_batch_maps_signature(types.float32), _batch_maps_signature(types.float64)], **_OPTIONS)
def batch_maps(flat: np.ndarray, x: np.ndarray, block: np.ndarray, out: np.ndarray, buffers: np.ndarray) -> None:
    """A chunk's network outputs ``out[m, branch, :, :rows]`` (``rows`` = ``x.shape[2]``, a whole number of tiles)
    from its features ``x[block[m], 0:4, :rows]``, for the nets packed in ``flat`` (``pack_batch``, in ``x``'s
    dtype). ``buffers`` (2, width x queries per tile) holds a tile's activations. GIL-free."""
    nets, depth, width, n_out = int(flat[0]), int(flat[1]), int(flat[2]), int(flat[3])
    act, tile = int(flat[4]), int(flat[5])
    rows = x.shape[2]
    features, outputs = x.reshape(-1), out.reshape(-1)
    first = (N_RAW + 1) * width  # sizes of each net's maps in ``flat``
    hidden = (width + 1) * width
    net_size = first + (depth - 1) * hidden + (width + 1) * n_out if depth else (N_RAW + 1) * n_out
    n_tile = width * tile
    for n in range(nets):
        start = BATCH_HEADER + n * net_size
        x0 = block[n // 2] * N_RAW * rows
        o0 = n * n_out * rows
        for q in range(0, rows, tile):
            src, s0, lds, n_in = features, x0 + q, rows, N_RAW
            p, cur = start, 0
            for _ in range(depth):
                dst = buffers[cur]
                panel = (n_in + 1) * TILE_ROWS
                for j in range(width // TILE_ROWS):
                    _TILE_4(flat, p + j * panel, src, s0, lds, dst, j * TILE_ROWS * tile, tile, n_in)
                _activate(dst, n_tile, act)
                p += width * (n_in + 1)
                src, s0, lds, n_in = dst, 0, tile, width
                cur = 1 - cur
            if n_out == 2:
                _TILE_2(flat, p, src, s0, lds, outputs, o0 + q, rows, n_in)
            else:
                _TILE_1(flat, p, src, s0, lds, outputs, o0 + q, rows, n_in)


def pack_batch(
    nets: Sequence[Sequence[tuple[np.ndarray, np.ndarray]]], depth: int, n_out: int, activation: str, dtype
) -> tuple[np.ndarray, int]:
    """(flat weights in ``dtype``, padded width) of ``nets`` for :func:`batch_maps`: the ``BATCH_HEADER`` values,
    then net by net (member-major: lift_0, drag_0, lift_1, ...) each map as panels of ``TILE_ROWS`` outputs (the
    output map: one panel of ``n_out``), a panel being its biases then each input's weights. ``nets`` as for
    :func:`pack`; hidden widths are zero-padded to a multiple of ``TILE_ROWS``."""
    widest = max((w.shape[0] for net in nets for w, _ in net[:depth]), default=0)
    width = -(-widest // TILE_ROWS) * TILE_ROWS
    code = ACTIVATION_CODES[activation] if depth else 0
    header = [len(nets), depth, width, n_out, code, tile_queries(dtype)]
    parts: list[np.ndarray] = [np.array(header, dtype=float)]
    for net in nets:
        n_in = N_RAW
        for i, (w, b) in enumerate(net):
            rows = n_out if i == depth else width
            wide, bias = np.zeros((rows, n_in)), np.zeros(rows)
            wide[: w.shape[0], : w.shape[1]] = w
            bias[: b.shape[0]] = b
            step = rows if i == depth else TILE_ROWS
            for j0 in range(0, rows, step):
                parts += [bias[j0 : j0 + step], wide[j0 : j0 + step].T.ravel()]
            n_in = width
    return np.ascontiguousarray(np.concatenate(parts), dtype=dtype), width


def _batch_outputs_signature(y_dtype) -> Any:
    f8 = _array(types.float64, 1)
    return types.void(
        _array(y_dtype, 4, True), _array(types.float64, 1, True), types.float64, _array(types.float64, 3, True),
        _array(types.int64, 1, True), _array(types.boolean, 1, True), types.float64, f8, f8,
    )  # fmt: skip


@njit([_batch_outputs_signature(types.float32), _batch_outputs_signature(types.float64)], **_OPTIONS)
def batch_outputs(
    net_out: np.ndarray,
    log_re: np.ndarray,
    log_re_shift: float,
    phys: np.ndarray,
    which: np.ndarray,
    positive_drag: np.ndarray,
    cd_floor: float,
    cl_out: np.ndarray,
    cd_out: np.ndarray,
) -> None:
    """The members' mean (CL, CD) of one chunk into ``cl_out``, ``cd_out`` (n values): member ``m``'s residuals
    from its output maps ``net_out[m, branch, :, :n]`` (``f``, or ``f + (ln Re - log_re_shift) * g``), applied to
    baseline ``which[m]``'s ``phys`` (CD multiplicative with a floor where ``positive_drag[m]``, else additive)."""
    n, members, n_out = cl_out.shape[0], net_out.shape[0], net_out.shape[2]
    for i in range(n):
        cl_out[i] = 0.0
        cd_out[i] = 0.0
    for m in range(members):
        lift, drag, cl_p, cd_p = net_out[m, 0, 0], net_out[m, 1, 0], phys[which[m], 0], phys[which[m], 1]
        lift_g, drag_g = net_out[m, 0, n_out - 1], net_out[m, 1, n_out - 1]
        coupled = 1.0 if n_out == 2 else 0.0
        positive = positive_drag[m]
        for i in range(n):
            g = coupled * (log_re[i] - log_re_shift)
            r_cl = float(lift[i]) + float(lift_g[i]) * g
            r_cd = float(drag[i]) + float(drag_g[i]) * g
            cl_out[i] += cl_p[i] + r_cl
            if positive:
                cd_out[i] += max(cd_p[i], cd_floor) * math.exp(r_cd)
            else:
                cd_out[i] += cd_p[i] + r_cd
    if members > 1:
        scale = 1.0 / members
        for i in range(n):
            cl_out[i] *= scale
            cd_out[i] *= scale


def pack(
    nets: Sequence[Sequence[tuple[np.ndarray, np.ndarray]]], depth: int, n_out: int, activation: str
) -> tuple[np.ndarray, int]:
    """(flat weights, width) of ``nets``, each a list of ``(W, b)`` float64 maps on the raw features (``depth``
    activated maps, then the output map with 1 or ``n_out`` rows; fewer rows are zero-padded: a model without
    ln-Re coupling in a stack with one has g = 0)."""
    widest = max((w.shape[0] for net in nets for w, _ in net[:depth]), default=0)
    width = -(-widest // PANEL) * PANEL  # whole panels (zero-padded neurons)
    code = ACTIVATION_CODES[activation] if depth else 0
    parts: list[np.ndarray] = [np.zeros(MODEL_HEADER), np.array([len(nets), depth, width, n_out, code], dtype=float)]
    for net in nets:
        n_in = N_RAW
        for i, (w, b) in enumerate(net[:depth]):
            wide = np.zeros((width, n_in))  # narrower nets: zero rows (their activation feeds nothing) ...
            wide[: w.shape[0], : w.shape[1]] = w  # ... and zero columns for the padded inputs
            bias = np.zeros(width)
            bias[: b.shape[0]] = b
            if i == 0:
                parts += [wide.T.ravel(), bias]
            else:  # panels: PANEL biases, then each input's PANEL weights
                for j0 in range(0, width, PANEL):
                    parts += [bias[j0 : j0 + PANEL], wide[j0 : j0 + PANEL].T.ravel()]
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
