"""Inference of the residual network without torch: about a microsecond for one query, a fraction of one per query
in bulk.

The torch state is turned into a short list of float64 affine maps per branch: input standardisation is folded
into the first layer, output de-standardisation into the last, and consecutive layers without an activation
between them are multiplied together. Two evaluators use those maps:

- ``SingleQuery`` (``NumpyForward.single``, ``StackedForward.single``): one query, for one model or K at once,
  in one compiled call (``kernels.residuals``, numba; ``with_model`` gives a ``kernels.Point``, which adds the
  physics baseline, the residuals and the members' mean to that call); the control loop's path.
- ``StackedForward``: many queries, for one model or K models at once (a seed ensemble): rows in chunks of about
  a thousand queries, each chunk three compiled GIL-free calls (``kernels.batch_inputs``: features and physics;
  ``kernels.batch_maps``: every member's network on register tiles of queries; ``kernels.batch_outputs``:
  residuals and the members' mean), so memory stays bounded and large batches are split over threads.
"""

from __future__ import annotations

import itertools
import os
import threading
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
from scipy.special import expit

from aerorom.rom import kernels
from aerorom.rom.features import BASE_INPUTS, CD_FLOOR, LIFT_FEATURE

RAW_FEATURES = (*BASE_INPUTS, LIFT_FEATURE)
LOG_RE_POSITION = RAW_FEATURES.index("log_re")


def _silu(h: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    return np.multiply(h, expit(h), out=out)


def _softplus(h: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    return np.logaddexp(0.0, h, out=out)


def _relu(h: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    return np.maximum(h, 0.0, out=out)


# Activations on float64 arrays, called like a ufunc as ``act(h, out)`` (out None: a new array; out h: in place):
# plain ufuncs where one exists (a Python wrapper costs ~0.1 us per layer on the single-query path), otherwise
# module functions (so a model pickles); must match network.ACTIVATIONS.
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


class NumpyForward:
    """Raw features in ``RAW_FEATURES`` order -> (CL residual, CD residual), float64.

    The raw layout is fixed (features a model does not use get zero weights), so callers never re-order inputs.
    ``branches`` keeps the lift and drag maps, ``[(W, b), ...]`` per branch, which each evaluator packs its own
    way: ``single_query`` (a :class:`SingleQuery`; ``single(alpha_deg, camber, log_re, cl_phys) -> [r_cl, r_cd]``
    is its ``residuals``) for one query, ``stacked`` (a :class:`StackedForward`) for batches. ``feature_mean`` is
    the training mean of each raw feature (0 if unused).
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
        self.depth, self.activation_name = depth, activation
        self.branches = (lift, drag)
        self.feature_mean = np.zeros(n)
        self.feature_mean[positions] = mean
        self.n_features = n
        self.single_query = SingleQuery([self])
        # the bound method itself, not a method calling it: the control loop's path saves a Python call (~0.1 us)
        self.single = self.single_query.residuals
        self.stacked = StackedForward([self])  # the batch evaluator of this one model

    def batch(self, features: np.ndarray) -> np.ndarray:
        """(N, F) raw features -> (N, 2) residuals."""
        return self.stacked.residuals(features)[0]

    def use_batch_dtype(self, dtype) -> None:
        """Evaluate batches (``PIROM.predict`` on arrays) in ``dtype``: float32 is ~2x faster at ~1e-6 relative
        accuracy (``StackedForward``); float64, the default, matches the single-query path to rounding."""
        self.stacked = StackedForward([self], dtype=dtype)


class SingleQuery:
    """One query through K models' float64 maps (``residuals``): ``(alpha_deg, camber, log_re, cl_phys)`` (Python
    floats) -> the residuals of every member as a list of floats, member-major ``[lift_0, drag_0, lift_1, ...]``,
    equal to ``StackedForward.residuals`` to rounding (~1e-15).

    One compiled call (``kernels.residuals``) evaluates every member and branch: NumPy's per-call overhead
    (~0.5 us a product or activation, two per layer and branch) was the whole cost of a query. The weights are
    packed once (``kernels.pack``); the output goes into a per-thread buffer, so concurrent callers stay apart.
    """

    def __init__(self, members: Sequence[NumpyForward]):
        members = list(members)
        depth = members[0].depth
        self.n_members, self.depth = len(members), depth
        self.re_linear = any(m.re_linear for m in members)
        self.n_out = 2 if self.re_linear else 1  # outputs per branch: the residual, or (f, g) with f + ln(Re) * g
        nets = [list(branch) for m in members for branch in m.branches]  # lift_0, drag_0, lift_1, ...
        self.flat, self.width = kernels.pack(nets, depth, self.n_out, members[0].activation_name)
        self.n_nets = len(nets)
        self._local = threading.local()

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        del state["_local"]  # per-thread buffers: rebuilt on first use after unpickling
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._local = threading.local()

    def _buffer(self) -> tuple[np.ndarray, Any]:
        """This thread's output buffer (one value per net) and a float memoryview of it (cheaper to read than the
        array)."""
        try:
            return self._local.out
        except AttributeError:  # this thread's first query
            out = np.empty(self.n_nets)
            self._local.out = out, out.data
            return self._local.out

    def residuals(self, alpha_deg: float, camber: float, log_re: float, cl_phys: float) -> list[float]:
        """The residuals of every member at raw features ``(alpha_deg, camber, ln Re, CL_phys)``, member-major."""
        out, values = self._buffer()
        kernels.residuals(self.flat, alpha_deg, camber, log_re, cl_phys, out)
        return values.tolist()

    def with_model(self, physics, positive_drag: bool) -> kernels.Point:
        """The whole single query of these members with their shared physics baseline and residual rule:
        ``point(alpha_deg [deg], camber [-], re [-]) -> (CL, CD)``, the members' mean, in one compiled call
        (``kernels.coefficients`` through ``kernels.Point``) for a plausible query."""
        return kernels.Point(kernels.with_model(self.flat, physics.scalar_params(), positive_drag, CD_FLOOR))


# ------------------------------------------------------------------------------------------------ batch evaluation
# Rows per chunk: the unit of work a thread takes. A chunk's buffers are a few values per row (the network's
# activations live in the kernel's per-tile buffer), so its size only trades the ~5 us of Python per chunk
# against how evenly two threads share a short batch (10,000 rows: ten chunks).
CHUNK_ROWS = 1024
# Large batches are split over threads (the kernels release the GIL); below this many rows per thread the hand-off
# (~50 us) is not worth it.
ROWS_PER_THREAD_MIN = 4096
# Thread cap; the default count is what BLAS itself would use (so OPENBLAS_NUM_THREADS=1 or a threadpoolctl limit,
# as the lap simulation and parallel worker processes set, keeps prediction on one core too).
MAX_THREADS = 8

_lock = threading.Lock()  # guards the module state below
_pool: ThreadPoolExecutor | None = None
_pool_workers, _pool_pid = 0, 0  # a forked child inherits the pool object but not its threads: make a new one
_blas_libs: list | None = None  # threadpoolctl controllers of the BLAS libraries, found on first use (~1 ms)
# Scratch memory per thread, reused across calls (allocating it and faulting its pages in cost ~15% of a
# 100-query call): keyed by the arrays' shapes, so it is never shared between threads and never mismatched.
_per_thread = threading.local()
SCRATCH_CACHE_ENTRIES = 8


def default_threads() -> int:
    """Threads a large batch uses by default: BLAS's own thread count (it reads an enclosing threadpoolctl limit
    or OPENBLAS_NUM_THREADS), at most ``MAX_THREADS``."""
    global _blas_libs
    if _blas_libs is None:
        from threadpoolctl import ThreadpoolController

        with _lock:
            if _blas_libs is None:
                _blas_libs = [lib for lib in ThreadpoolController().lib_controllers if lib.user_api == "blas"]
    counts = [lib.num_threads for lib in _blas_libs]
    return max(1, min(max(counts) if counts else 1, MAX_THREADS))


def _thread_pool(workers: int) -> ThreadPoolExecutor:
    global _pool, _pool_workers, _pool_pid
    with _lock:
        if _pool is None or _pool_workers < workers or _pool_pid != os.getpid():
            _pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="aerorom-forward")
            _pool_workers, _pool_pid = workers, os.getpid()
        return _pool


def warm_up() -> None:
    """Find the BLAS libraries and start the worker threads now, so the first large batch does not pay for it."""
    n = default_threads()
    if n > 1:
        list(_thread_pool(n - 1).map(abs, range(n - 1)))


BATCH_DTYPES = ("float64", "float32")


def check_batch_dtype(dtype) -> np.dtype:
    """``dtype`` as a NumPy dtype if the batch path evaluates in it (``BATCH_DTYPES``), else a ValueError naming it."""
    try:
        checked = None if dtype is None else np.dtype(dtype)  # np.dtype(None) would be float64
    except TypeError:
        checked = None
    if checked is None or checked.name not in BATCH_DTYPES:
        raise ValueError(f"batch dtype {dtype!r} is not one of {', '.join(BATCH_DTYPES)}")
    return checked


class StackedForward:
    """K ``NumpyForward`` models evaluated together: raw features -> per-member residuals, or physics + network
    -> the members' mean (CL, CD) (a seed ensemble), in one pass over the data.

    Members must share ``depth`` and activation; widths may differ (narrower members are padded with neurons
    whose outgoing weights are zero) and so may ``re_coupling``. ``dtype=np.float32`` halves the arithmetic at
    ~1e-6 relative accuracy (tests/rom/test_forward.py states the bound); float64 (the default) matches the
    per-query path to rounding (~1e-15).

    Rows go in chunks of ``CHUNK_ROWS`` through three compiled, GIL-free calls: the features and physics
    (``kernels.batch_inputs``), every map and activation of every member and branch on tiles of 24 (float32) or
    12 (float64) queries held in L1 (``kernels.batch_maps``, register-tiled), and the residuals with the members'
    mean (``kernels.batch_outputs``). Features are stored feature-major, ``(blocks, 4, rows)``, so a tile's inputs
    are contiguous vectors; the outputs ``(K, 2, n_out, rows)``.
    """

    def __init__(self, members: Sequence[NumpyForward], dtype=np.float64):
        members = list(members)
        if not members:
            raise ValueError("StackedForward needs at least one model")
        self.members = members
        self.dtype = check_batch_dtype(dtype)
        depths = {m.depth for m in members}
        activations = {m.activation_name for m in members if m.depth > 0}
        if len(depths) > 1 or len(activations) > 1:
            raise ValueError(
                f"stacked models must share depth and activation, got depths {sorted(depths)} and "
                f"activations {sorted(activations)}"
            )
        self.n_members, self.depth = len(members), depths.pop()
        self.activation_name = activations.pop() if activations else None
        self.re_linear = any(m.re_linear for m in members)
        self.n_out = 2 if self.re_linear else 1  # outputs per branch: the residual, or (f, g): f + ln(Re) * g
        # float32 only: features enter centred on the training mean, so float32 rounding of e.g. ln Re ~ 13.8
        # does not swamp the standardised input; float64 keeps the raw features (the per-query path's arithmetic)
        self.center = members[0].feature_mean.copy() if self.dtype == np.float32 else np.zeros(members[0].n_features)
        nets = []  # member-major: lift_0, drag_0, lift_1, ...
        for member in members:
            for branch in member.branches:
                maps = list(branch)
                w, b = maps[0]  # input x - center: W x + b == W (x - center) + (b + W center)
                maps[0] = (w, b + w @ self.center)
                if member.re_linear and self.dtype == np.float32:
                    # residual f + L*g with L = ln Re; the kernel multiplies g by the centred L - c, so f += c*g
                    w, b = maps[-1]
                    c = self.center[LOG_RE_POSITION]
                    maps[-1] = (np.vstack([w[0] + c * w[1], w[1]]), np.array([b[0] + c * b[1], b[1]]))
                nets.append(maps)
        self.n_nets = len(nets)
        self._flat, self.width = kernels.pack_batch(
            nets, self.depth, self.n_out, self.activation_name or "tanh", self.dtype
        )
        self.tile = kernels.tile_queries(self.dtype)
        self.chunk_rows = -(-CHUNK_ROWS // self.tile) * self.tile
        # the single-query path (residuals of every member, member-major) always runs in float64: its cost is call
        # overhead, not arithmetic; one member's is that model's own (one copy of its maps)
        self.single_query = members[0].single_query if self.n_members == 1 else SingleQuery(members)
        self.single = self.single_query.residuals

    def astype(self, dtype) -> StackedForward:
        """The same members evaluated in ``dtype`` (float64 or float32; see the class docstring for float32's
        accuracy). The single-query path stays float64 either way (the same ``SingleQuery``)."""
        if np.dtype(dtype) == self.dtype:
            return self
        other = StackedForward(self.members, dtype=dtype)
        other.single_query, other.single = self.single_query, self.single
        return other

    @property
    def flops_per_query(self) -> int:
        """Multiply-adds x 2 of the kernel's maps per query (including the padding of widths to whole tiles)."""
        n_raw = len(RAW_FEATURES)
        if not self.depth:
            return 2 * self.n_nets * self.n_out * n_raw
        h = self.width
        return 2 * self.n_nets * (h * n_raw + (self.depth - 1) * h * h + self.n_out * h)

    @property
    def activations_per_query(self) -> int:
        return self.n_nets * self.width * self.depth

    # ------------------------------------------------------------------------------------------- kernel
    def _layout(self, n: int) -> int:
        """Columns of a chunk of ``n`` rows: a whole number of the kernel's tiles."""
        return -(-n // self.tile) * self.tile

    def _scratch(self, rows: int, n_inputs: int) -> dict:
        """Scratch arrays for chunks of ``rows`` columns, laid out as the kernels want them."""
        dt = self.dtype
        return {
            "x": np.zeros((n_inputs, len(RAW_FEATURES), rows), dt),  # zeros: padding columns stay finite
            "out": np.empty((self.n_members, 2, self.n_out, rows), dt),
            "res": np.empty((self.n_members, 2, rows)),
            "log_re": np.empty(rows),
            "phys": np.empty((n_inputs, 2, rows)),  # each distinct baseline's (CL, CD)
            "tile": np.empty((2, max(self.width, 1) * self.tile), dt),  # a tile's activations (kernels.batch_maps)
        }

    def _cached_scratch(self, rows: int, n_inputs: int) -> dict:
        """``_scratch`` from this thread's cache. Reuse is safe: every buffer is written before it is read."""
        cache = getattr(_per_thread, "scratch", None)
        if cache is None:
            cache = _per_thread.scratch = {}
        key = (self.n_members, self.width, self.n_out, self.dtype.char, rows, n_inputs)
        scratch = cache.get(key)
        if scratch is None:
            if len(cache) >= SCRATCH_CACHE_ENTRIES:
                cache.clear()
            scratch = cache[key] = self._scratch(rows, n_inputs)
        return scratch

    @staticmethod
    def _shrink(scratch: dict, rows: int) -> dict:
        """The same memory as contiguous arrays of ``rows`` columns (for a shorter last chunk)."""

        def cut(a):
            return a.reshape(-1)[: a.size // a.shape[-1] * rows].reshape(*a.shape[:-1], rows)

        return {key: a if key == "tile" else cut(a) for key, a in scratch.items()}

    def _maps(self, v: dict, blocks: np.ndarray) -> None:
        """The output maps ``v["out"]`` (K, 2, n_out, rows) of the features already in ``v["x"]``; member ``m``
        reads input block ``blocks[m]``."""
        kernels.batch_maps(self._flat, v["x"], blocks, v["out"], v["tile"])

    def _network(self, v: dict, n: int, log_re: np.ndarray) -> np.ndarray:
        """Residuals (K, 2, n) float64 of the features already in ``v["x"][..., :n]`` (a ``_scratch`` dict)."""
        self._maps(v, np.zeros(self.n_members, dtype=np.int64))
        out, res = v["out"][..., :n], v["res"][..., :n]
        if self.re_linear:  # f + L*g, L = ln Re (float64) or ln Re - c (float32, weights shifted to match)
            g = v["x"][:, None, LOG_RE_POSITION, :n] if self.dtype == np.float32 else log_re
            np.multiply(out[:, :, 1], g, out=res)
            np.add(res, out[:, :, 0], out=res)
        else:
            np.copyto(res, out[:, :, 0])
        return res

    def _fill(self, x: np.ndarray, column: int, values: np.ndarray) -> None:
        """Write raw feature ``column`` (minus its centre in float32) into the first columns of ``x[:, column]``."""
        target = x[:, column, : len(values)]
        c = self.center[column]
        if c:
            np.subtract(values, c, out=target)
        else:
            np.copyto(target, values)  # casts to float32 if needed

    def _chunks(self, lo: int, hi: int, n_inputs: int):
        """(start, stop, scratch) for the chunks of rows [lo, hi); scratch columns beyond stop - start are
        padding up to a whole number of tiles."""
        if hi <= lo:
            return
        rows = self._layout(min(hi - lo, self.chunk_rows))  # chunk_rows itself: whole tiles, no padding
        scratch = self._cached_scratch(rows, n_inputs)
        for start in range(lo, hi, self.chunk_rows):
            stop = min(start + self.chunk_rows, hi)
            cols = self._layout(stop - start)
            yield start, stop, scratch if cols == rows else self._shrink(scratch, cols)

    # ------------------------------------------------------------------------------------------- public
    def residuals(self, features: np.ndarray, threads: int | None = None) -> np.ndarray:
        """(N, F) raw features -> (K, N, 2) residuals of each member (float64)."""
        features = np.asarray(features, dtype=np.float64)
        result = np.empty((self.n_members, features.shape[0], 2))

        def run(lo: int, hi: int) -> None:
            for start, stop, v in self._chunks(lo, hi, 1):
                block = features[start:stop].T
                for j in range(block.shape[0]):
                    self._fill(v["x"], j, block[j])
                res = self._network(v, stop - start, block[LOG_RE_POSITION])
                np.copyto(result[:, start:stop], res.transpose(0, 2, 1))

        self._parallel(run, features.shape[0], threads)
        return result

    def predict(
        self,
        alpha_deg: np.ndarray,
        camber: np.ndarray,
        re: np.ndarray,
        physics,
        positive_drag,
        threads: int | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Mean over members of (CL, CD) = physics + residual, for 1-D float arrays of validated queries.

        ``physics``: one baseline (a ``PhysicsBaseline``: its ``scalar_params``) shared by all members, or one per
        member; ``positive_drag``: one flag or one per member. Chunk by chunk, the features and the physics
        (``kernels.batch_inputs``), the network (stacked matmuls and activations) and the residuals with the
        members' mean (``kernels.batch_outputs``) run as a few GIL-free calls, so threads scale and the working set
        is a few MB whatever N is; members with equal physics parameters share one evaluation of it.
        ``threads``: None = ``default_threads()``.
        """
        k = self.n_members
        physics = list(physics) if isinstance(physics, (list, tuple)) else [physics]
        flags = list(positive_drag) if isinstance(positive_drag, (list, tuple)) else [positive_drag] * k
        if len(physics) not in (1, k) or len(flags) != k:
            raise ValueError(
                f"need one physics baseline (or one per member) and one positive_drag flag per member ({k})"
            )
        baselines, which = _distinct(physics) if len(physics) > 1 else (physics, [0] * k)
        params = np.array([p.scalar_params() for p in baselines], dtype=np.float64)
        shared = len(baselines) == 1
        # one input block for all members if they share the physics, else one per member (the matmul broadcasts
        # over members either way); block p's CL_phys is baseline block_baseline[p]'s
        n_blocks = 1 if shared else k
        block_baseline = np.array([0] if shared else which, dtype=np.int64)
        member_block = np.zeros(k, dtype=np.int64) if shared else np.arange(k, dtype=np.int64)
        member_baseline = np.array(which, dtype=np.int64)
        positive = np.array([bool(f) for f in flags])
        alpha_deg, camber, re = (np.ascontiguousarray(v, dtype=np.float64) for v in (alpha_deg, camber, re))
        n_rows = alpha_deg.shape[0]
        cl_out, cd_out = np.empty(n_rows), np.empty(n_rows)
        shift = float(self.center[LOG_RE_POSITION])  # float32 weights expect ln Re - centre (0 in float64)

        def run(lo: int, hi: int) -> None:
            for start, stop, v in self._chunks(lo, hi, n_blocks):
                log_re = v["log_re"][: stop - start]
                kernels.batch_inputs(
                    params, block_baseline, alpha_deg[start:stop], camber[start:stop], re[start:stop],
                    self.center, v["x"], log_re, v["phys"],
                )  # fmt: skip
                self._maps(v, member_block)
                kernels.batch_outputs(
                    v["out"], log_re, shift, v["phys"], member_baseline, positive, CD_FLOOR,
                    cl_out[start:stop], cd_out[start:stop],
                )  # fmt: skip

        self._parallel(run, n_rows, threads)
        return cl_out, cd_out

    def _parallel(self, run, n_rows: int, threads: int | None) -> None:
        """Run ``run(lo, hi)`` over [0, n_rows), chunk by chunk; when large, on several threads that each take the
        next chunk when free. Taken, not assigned: waking a pool thread costs 0.1-3 ms on a shared 2-core VM, and
        with one contiguous part per thread a late start delayed the whole batch (10,000 queries of tuned: 0.31 ->
        0.23 us a query). Each chunk's arithmetic is the same whichever thread runs it: results are identical."""
        n = 1
        if n_rows >= 2 * ROWS_PER_THREAD_MIN:
            n = default_threads() if threads is None else threads
            n = max(1, min(n, MAX_THREADS, n_rows // ROWS_PER_THREAD_MIN))
        if n == 1:
            run(0, n_rows)
            return
        step = self.chunk_rows
        starts = range(0, n_rows, step)
        taken = itertools.count()  # next() on it is atomic (one C call under the GIL): each chunk is taken once

        def work() -> None:
            for i in taken:
                if i >= len(starts):
                    return
                run(starts[i], min(starts[i] + step, n_rows))

        futures = [_thread_pool(n - 1).submit(work) for _ in range(n - 1)]
        try:
            work()  # this thread takes chunks too
        finally:
            for future in futures:
                future.result()


def _distinct(physics: list) -> tuple[list, list[int]]:
    """Distinct baselines (equal ``to_dict()`` counts as the same) and each member's index into them."""
    baselines: list[Any] = []
    keys: list[Any] = []
    which: list[int] = []
    for p in physics:
        key = p.to_dict() if hasattr(p, "to_dict") else id(p)
        for i, (q, other) in enumerate(zip(baselines, keys)):
            if q is p or other == key:
                which.append(i)
                break
        else:
            baselines.append(p)
            keys.append(key)
            which.append(len(baselines) - 1)
    return baselines, which
