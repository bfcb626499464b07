"""The compiled single-query kernel: its tanh and its weight layout (the paths built on it: test_forward.py)."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest
from numba import njit

from aerorom.rom import kernels
from aerorom.rom.forward import NUMPY_ACTIVATIONS


@njit
def _tanh_of(values):
    out = np.empty_like(values)
    for i in range(values.size):
        out[i] = kernels.tanh(values[i])
    return out


def test_tanh_is_within_1e_15_relative_everywhere():
    rng = np.random.default_rng(0)
    x = np.concatenate(
        [
            np.linspace(-25.0, 25.0, 400_001),
            rng.normal(scale=3.0, size=100_000),
            np.geomspace(1e-300, 1e-3, 2000),  # tiny: tanh x = x to the last bit matters for relative error
            -np.geomspace(1e-300, 1e-3, 2000),
            [0.0, 19.999, 20.0, 20.001, 1e3, 1e300, -1e300, np.finfo(float).max],
        ]
    )
    got, want = _tanh_of(x), np.tanh(x)
    rel = np.abs(got - want) / np.maximum(np.abs(want), np.finfo(float).tiny)
    assert rel.max() < 1e-15
    np.testing.assert_array_equal(_tanh_of(-x), -got)  # odd, exactly
    assert math.copysign(1.0, _tanh_of(np.array([-0.0]))[0]) == -1.0  # the sign of zero kept
    assert np.all(np.abs(got) <= 1.0)


def test_the_activation_pass_is_the_kernel_tanh_in_either_dtype():
    """``_activate``, the one activation pass of the single query and of the batch kernel's tiles (so both paths
    agree to the bit on it): ``tanh`` on float64 arrays, ``tanh_f4`` on float32 ones, and only the first n."""
    x = np.random.default_rng(3).normal(scale=4.0, size=1000)
    y = x.copy()
    kernels._activate(y, y.size, kernels.ACTIVATION_CODES["tanh"])
    np.testing.assert_allclose(y, _tanh_of(x), rtol=1e-15, atol=0.0)  # this file's njit contracts differently
    np.testing.assert_allclose(y, np.tanh(x), rtol=2e-15, atol=0.0)  # NumPy's own tanh is 1-2 ulp off
    x32 = x.astype(np.float32)
    kernels._activate(x32, 600, kernels.ACTIVATION_CODES["tanh"])  # the first 600 only
    assert x32.dtype == np.float32
    np.testing.assert_allclose(x32[:600], np.tanh(x[:600]), rtol=4e-7, atol=0.0)
    np.testing.assert_array_equal(x32[600:], x[600:].astype(np.float32))


def _tanh_f4(x: np.ndarray) -> np.ndarray:
    out = x.copy()
    kernels._activate(out, out.size, kernels.ACTIVATION_CODES["tanh"])
    return out


def test_float32_tanh_is_within_4e_7_relative_odd_and_bounded():
    """The float32 batch activation (``tanh_f4``, a rational function): float32 arithmetic throughout,
    within a few roundings of NumPy's float32 tanh (< 3e-7 against its 1.1e-7), exactly odd, exact for tiny x,
    never beyond +-1 and saturating to +-1; NaN stays NaN."""
    rng = np.random.default_rng(1)
    x = np.concatenate(
        [
            np.linspace(-12.0, 12.0, 200_001),
            rng.normal(scale=3.0, size=50_000),
            np.geomspace(1e-38, 1e-2, 1000),
            [0.0, 9.4, 9.5, 9.6, 1e30, np.inf],
        ]
    ).astype(np.float32)
    got = _tanh_f4(x)
    assert got.dtype == np.float32
    exact = np.tanh(x.astype(np.float64))
    assert np.max(np.abs(got - exact) / np.maximum(np.abs(exact), 1e-38)) < 4e-7
    np.testing.assert_array_equal(_tanh_f4(-x), -got)
    assert np.all(np.abs(got) <= 1.0) and got[-1] == 1.0
    tiny = np.geomspace(1e-38, 1e-4, 100).astype(np.float32)
    np.testing.assert_array_equal(_tanh_f4(tiny), tiny)  # tanh x = x to float32 precision there
    nan = _tanh_f4(np.array([np.nan, 1.0], dtype=np.float32))
    assert np.isnan(nan[0]) and nan[1] == np.float32(np.tanh(1.0))


def _random_nets(rng, n_nets, depth, widths, n_out):
    nets = []
    for k in range(n_nets):
        width, n_in, net = widths[k % len(widths)], kernels.N_RAW, []
        for _ in range(depth):
            net.append((rng.normal(size=(width, n_in)) / math.sqrt(n_in), rng.normal(size=width)))
            n_in = width
        rows = 1 + (k % n_out)  # some nets with fewer output rows (zero g), as a model without ln-Re coupling
        net.append((rng.normal(size=(rows, n_in)), rng.normal(size=rows)))
        nets.append(net)
    return nets


def _numpy_residuals(nets, depth, activation, x):
    act = NUMPY_ACTIVATIONS[activation] if depth else None
    out = []
    for net in nets:
        h = x
        for w, b in net[:depth]:
            h = act(w @ h + b)
        w, b = net[depth]
        y = w @ h + b
        out.append(y[0] + (x[kernels.LOG_RE] * y[1] if len(y) > 1 else 0.0))
    return np.array(out)


@pytest.mark.parametrize("activation", sorted(kernels.ACTIVATION_CODES))
@pytest.mark.parametrize(
    ("depth", "widths", "n_out"),
    [(0, [0], 2), (1, [7], 1), (3, [16, 9, 13], 2), (2, [64], 2), (3, [56, 24], 1), (2, [40, 33], 2)],
)
def test_kernel_equals_the_numpy_network(activation, depth, widths, n_out):
    """Members of different widths padded into one stack, any activation, with and without ln-Re coupling; hidden
    maps of 1 to 8 panels (every pass of ``_hidden_map``: 6, 4, 2 and 1 panels)."""
    rng = np.random.default_rng(depth * 10 + n_out + len(widths))
    nets = _random_nets(rng, 6, depth, widths, n_out)
    flat, width = kernels.pack(nets, depth, n_out, activation)
    assert width == (-(-max(widths) // kernels.PANEL) * kernels.PANEL if depth else 0)  # whole panels
    out = np.full(len(nets), np.nan)
    for x in rng.normal(scale=[8.0, 0.03, 1.0, 0.8], size=(50, 4)) + [0.0, 0.0, 13.0, 0.0]:
        kernels.residuals(flat, *x, out)
        np.testing.assert_allclose(out, _numpy_residuals(nets, depth, activation, x), rtol=1e-12, atol=1e-12)


def test_kernel_is_compiled_before_the_first_query():
    """Explicit signatures: the machine code exists at import (compiled or loaded from the cache), so a first
    query costs what any other does."""
    for kernel in (kernels.residuals, kernels.coefficients):
        assert len(kernel.signatures) == 1
        assert kernel.nopython_signatures
    for kernel in (kernels.batch_inputs, kernels.batch_outputs):  # float32 and float64 networks
        assert len(kernel.signatures) == 2
        assert kernel.nopython_signatures


def _physics_then_mean(params, positive_drag, nets, depth, x):
    """The single query as PIROM / PIROMEnsemble composed it in Python: baseline, networks, residuals, mean."""
    a0, a1, b0, b1, g0, g1, g2, k0, k1 = params
    alpha, camber, re = x
    cl = (a0 + a1 * camber) * (math.radians(alpha) - (b0 + b1 * camber))
    cd = g0 + g1 * camber + g2 * math.log(re) + (k0 + k1 * camber) * cl**2
    res = _numpy_residuals(nets, depth, "tanh", np.array([alpha, camber, math.log(re), cl]))
    if positive_drag:
        return cl + res[0::2].mean(), max(cd, 1e-4) * np.exp(res[1::2]).mean()
    return cl + res[0::2].mean(), cd + res[1::2].mean()


@pytest.mark.parametrize("positive_drag", [True, False])
@pytest.mark.parametrize("members", [1, 3])
def test_coefficients_are_the_baseline_plus_the_members_mean_residual(positive_drag, members):
    rng = np.random.default_rng(members)
    nets = [[(w / 4, b / 4) for w, b in net] for net in _random_nets(rng, 2 * members, 2, [16, 12], 2)]
    params = (5.7, 2.0, -0.035, -0.9, 0.03, -0.1, -0.0015, 0.004, 0.02)  # a plausible fitted baseline
    flat = kernels.with_model(kernels.pack(nets, 2, 2, "tanh")[0], params, positive_drag, 1e-4)
    point = kernels.Point(flat)
    for alpha, camber, log_re in rng.uniform([-8.0, 0.0, 11.9], [20.0, 0.06, 14.5], size=(40, 3)):
        x = (alpha, camber, math.exp(log_re))
        want = _physics_then_mean(params, positive_drag, nets, 2, x)
        np.testing.assert_allclose(kernels.coefficients(flat, *x), want, rtol=1e-12)
        assert point(*x) == kernels.coefficients(flat, *x)  # the same compiled function, without the dispatch
    # the drag floor: a baseline CD below it is raised to it before the multiplicative residual
    low = kernels.with_model(flat, (*params[:4], -1.0, *params[5:]), positive_drag, 1e-4)
    assert kernels.coefficients(low, 5.0, 0.02, 1e6)[1] == pytest.approx(
        _physics_then_mean((*params[:4], -1.0, *params[5:]), positive_drag, nets, 2, (5.0, 0.02, 1e6))[1], rel=1e-12
    )


def test_point_pickles_as_its_vector_and_calls_the_compiled_function():
    rng = np.random.default_rng(5)
    nets = _random_nets(rng, 2, 2, [8], 1)
    params = (5.7, 2.0, -0.035, -0.9, 0.03, -0.1, -0.0015, 0.004, 0.02)
    point = kernels.Point(kernels.with_model(kernels.pack(nets, 2, 1, "tanh")[0], params, True, 1e-4))
    clone = pickle.loads(pickle.dumps(point))
    assert clone(4.0, 0.02, 5e5) == point(4.0, 0.02, 5e5)
    np.testing.assert_array_equal(clone.flat, point.flat)
    assert point.func is not kernels.coefficients  # numba's compiled entry point, not the dispatcher


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
@pytest.mark.parametrize("n_out", [1, 2])
def test_batch_glue_is_the_single_query_arithmetic(dtype, n_out):
    """batch_inputs + the members' output maps + batch_outputs give what the single query gives: the baseline of
    each member's physics, the centred features, ln-Re coupling, both drag rules and the members' mean."""
    rng = np.random.default_rng(11 + n_out)
    n, members = 37, 3
    params = np.array(
        [
            (5.7, 2.0, -0.035, -0.9, 0.03, -0.1, -0.0015, 0.004, 0.02),
            (5.5, 1.0, -0.03, -0.8, 0.02, -0.1, -0.001, 0.005, 0.01),
        ]
    )
    which = np.array([0, 1, 1])
    positive = np.array([True, False, True])
    a, c, log_re_in = np.ascontiguousarray(rng.uniform([-8.0, 0.0, 11.9], [20.0, 0.06, 14.5], size=(n, 3)).T)
    re = np.exp(log_re_in)
    for v in (a, c, re):  # read-only inputs (a DataFrame's columns) are accepted
        v.flags.writeable = False
    centre = np.array([3.0, 0.02, 13.0, 0.4]) if dtype == np.float32 else np.zeros(4)
    x = np.zeros((members, 5, n + 3), dtype)
    log_re, phys = np.empty(n + 3), np.empty((members, 2, n + 3))
    kernels.batch_inputs(params, which, a, c, re, centre, x, log_re, phys)
    for b, p in enumerate(params):
        for i in range(n):
            cl, cd = kernels._baseline.py_func(p, a[i], c[i], math.log(re[i]))
            assert phys[b, :, i] == pytest.approx([cl, cd], rel=1e-13, abs=1e-15)
    for m in range(members):
        want = np.array([a, c, log_re[:n], phys[which[m], 0, :n]])
        np.testing.assert_allclose(x[m, :4, :n].astype(float) + centre[:, None], want, rtol=1e-6, atol=1e-6)
    net_out = rng.normal(0.0, 0.1, (members, 2, n_out, n + 3)).astype(dtype)
    cl_out, cd_out = np.empty(n), np.empty(n)
    shift = 13.0
    kernels.batch_outputs(net_out, log_re, shift, phys, which, positive, 1e-4, cl_out, cd_out)
    f = net_out[:, :, 0, :n].astype(float)
    r = f + (net_out[:, :, 1, :n].astype(float) * (log_re[:n] - shift) if n_out == 2 else 0.0)
    cl_p, cd_p = phys[which, 0, :n], phys[which, 1, :n]
    cd_each = np.where(positive[:, None], np.maximum(cd_p, 1e-4) * np.exp(r[:, 1]), cd_p + r[:, 1])
    np.testing.assert_allclose(cl_out, (cl_p + r[:, 0]).mean(0), rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(cd_out, cd_each.mean(0), rtol=1e-13, atol=1e-15)


def test_the_model_header_needs_the_nine_baseline_parameters():
    flat, _ = kernels.pack([[(np.ones((1, 4)), np.zeros(1))]] * 2, 0, 1, "tanh")
    with pytest.raises(ValueError, match="nine parameters"):
        kernels.with_model(flat, (1.0, 2.0), True, 1e-4)
    assert np.all(flat[: kernels.MODEL_HEADER] == 0.0)  # pack leaves it empty; with_model returns a copy
