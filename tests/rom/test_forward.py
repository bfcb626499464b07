"""The fast batch path (``forward.StackedForward``, chunked, threaded, optionally float32) computes what the
reference paths compute: the per-row path, the pre-chunking batch formula and the torch network; ensembles are
the mean of their members; memory stays bounded. No timing assertions (benchmarks/rom_throughput.py times it)."""

from __future__ import annotations

import json
import pickle
import tracemalloc
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest
import torch

from aerorom.rom import PIROM
from aerorom.rom import forward as fw
from aerorom.rom.baseline import PhysicsBaseline
from aerorom.rom.config import ModelConfig
from aerorom.rom.features import apply_residuals, feature_names
from aerorom.rom.train import build_network, predict_torch

torch.set_num_threads(1)
GOLDEN = Path(__file__).resolve().parents[2] / "tests" / "fixtures" / "rom_golden"
EXACT = 1e-12  # float64 fast path against the reference paths (absolute; CL ~1, CD ~0.01)
# float32 fast path: |dCL| <= F32_CL and |dCD| <= F32_CD_REL * CD on trained models (measured: ~4e-7 and ~8e-7
# on iteration2 / the width-48 tuned architecture over and beyond the training envelope)
F32_CL, F32_CD_REL = 1e-5, 1e-5
TYPICAL = {"alpha_deg": (4.0, 6.0), "camber": (0.02, 0.015), "log_re": (13.3, 0.5), "cl_phys": (0.45, 0.6)}
PHYSICS = {
    "attached_alpha_deg": [-5.0, 10.0],
    "lift": {"a0": 6.1, "a1": 4.0, "b0": -0.002, "b1": -1.1},
    "drag": {"g0": 0.02, "g1": 0.03, "g2": -0.001, "k0": 0.008, "k1": -0.05},
}
ENVELOPE = {"alpha_deg": (-5.0, 15.0), "camber": (0.0, 0.05), "re": (2e5, 1e6)}


def random_rom(seed: int, weight_scale: float = 1.0, physics: dict | None = None, **overrides):
    """An untrained PIROM with random weights (torch's init, scaled) and plausible scalers; its torch network."""
    cfg = ModelConfig(name="random", **overrides)
    torch.manual_seed(seed)
    net = build_network(cfg)
    with torch.no_grad():
        for p in net.parameters():
            p.mul_(weight_scale).add_(0.1 * torch.randn_like(p))
    names = feature_names(cfg.inputs, cfg.lift_input, cfg.lift_cl_phys)
    scalers = {
        "feature_names": names,
        "feature_mean": [TYPICAL[n][0] for n in names],
        "feature_std": [TYPICAL[n][1] for n in names],
        "target_mean": [0.01, -0.05],
        "target_std": [0.05, 0.2],
    }
    state = {k: v.detach().numpy().copy() for k, v in net.state_dict().items()}
    rom = PIROM(asdict(cfg), PhysicsBaseline.from_dict(physics or PHYSICS), ENVELOPE, scalers=scalers, state=state)
    rom.outside = "extrapolate"  # the paths are compared over and well beyond the envelope
    return rom, net


def golden_rom() -> PIROM:
    rom = PIROM.load(GOLDEN)
    rom.outside = "extrapolate"  # compared over and well beyond its training box, as the random models
    return rom


def queries(n: int, seed: int = 0):
    """Valid queries over and well beyond the envelope (deep stall, Re 1e4..1e8)."""
    rng = np.random.default_rng(seed)
    return rng.uniform(-30, 40, n), rng.uniform(-0.05, 0.12, n), np.exp(rng.uniform(np.log(1e4), np.log(1e8), n))


def reference_batch(forward: fw.NumpyForward, features: np.ndarray) -> np.ndarray:
    """The whole-array formula on each branch's folded ``(W, b)`` maps, one branch at a time."""
    act = fw.NUMPY_ACTIVATIONS.get(forward.activation_name)
    out = []
    for branch in forward.branches:
        h = features
        for w, b in branch[: forward.depth]:
            h = act(h @ w.T + b)
        w, b = branch[forward.depth]
        y = h @ w.T + b
        out.append(y[:, 0] + features[:, fw.LOG_RE_POSITION] * y[:, 1] if forward.re_linear else y[:, 0])
    return np.column_stack(out)


def reference_predict(rom: PIROM, a, c, r):
    cl_phys, cd_phys = rom.physics.predict(a, c, r)
    raw = np.column_stack([a, c, np.log(r), cl_phys])
    return apply_residuals(cl_phys, cd_phys, reference_batch(rom.forward, raw), rom.positive_drag)


def per_row(rom: PIROM, a, c, r):
    rows = [rom._predict_scalar(float(x), float(y), float(z)) for x, y, z in zip(a, c, r)]
    return np.array([p[0] for p in rows]), np.array([p[1] for p in rows])


def assert_close(got, want, atol=EXACT):
    np.testing.assert_allclose(got[0], want[0], rtol=0, atol=atol)
    np.testing.assert_allclose(got[1], want[1], rtol=0, atol=atol)


SHAPES = [
    {},  # iteration2's architecture at width 32
    {"width": 48, "re_coupling": "linear"},  # tuned's architecture
    {"width": 8},
    {"width": 5, "activation": "relu"},
    {"activation": "silu", "linear_layers": 3},
    {"activation": "softplus", "depth": 1, "inputs": ["alpha_deg", "log_re"]},
    {"activation": "sigmoid", "depth": 3, "width": 12},
    {"activation": "sigmoid", "depth": 0, "linear_layers": 1},
    {"re_coupling": "linear", "lift_input": False, "positive_drag": False, "linear_layers": 2},
    {"lift_cl_phys": True, "re_coupling": "linear", "depth": 4, "width": 16},
]


@pytest.mark.parametrize("overrides", SHAPES)
def test_fast_path_equals_reference_paths_on_random_models(overrides):
    rom, net = random_rom(3, **overrides)
    a, c, r = queries(3 * fw.CHUNK_ROWS + 17)  # several chunks and a short last one
    fast = rom.predict(a, c, r)
    assert_close(fast, reference_predict(rom, a, c, r))
    assert_close((fast[0][:300], fast[1][:300]), per_row(rom, a[:300], c[:300], r[:300]))
    assert_close(fast, predict_torch(net, rom, a, c, r), atol=1e-10)  # torch: other rounding of the scalers


def test_fast_path_equals_reference_on_the_golden_fixture():
    rom = golden_rom()
    a, c, r = queries(20000, seed=5)
    fast = rom.predict(a, c, r)
    assert_close(fast, reference_predict(rom, a, c, r))
    assert_close((fast[0][:500], fast[1][:500]), per_row(rom, a[:500], c[:500], r[:500]))
    golden = json.loads((GOLDEN / "golden.json").read_text())
    qa, qc, qr = (np.array(col, dtype=float) for col in zip(*golden["queries"]))
    big = [np.tile(q, 1000) for q in (qa, qc, qr)]  # the golden queries inside a large (chunked) batch
    cl, cd = rom.predict(*big)
    np.testing.assert_allclose(cl.reshape(1000, -1), np.broadcast_to(golden["cl"], (1000, len(qa))), rtol=0, atol=EXACT)
    np.testing.assert_allclose(cd.reshape(1000, -1), np.broadcast_to(golden["cd"], (1000, len(qa))), rtol=0, atol=1e-14)


def test_batch_residuals_keep_their_shape_and_values():
    rom, _ = random_rom(4, re_coupling="linear")
    a, c, r = queries(5000)
    raw = np.column_stack([a, c, np.log(r), rom.physics.predict(a, c, r)[0]])
    got = rom.forward.batch(raw)
    assert got.shape == (5000, 2)
    np.testing.assert_allclose(got, reference_batch(rom.forward, raw), rtol=0, atol=EXACT)


def test_small_batches_broadcasting_and_empty_input():
    rom, _ = random_rom(5)
    for n in (0, 1, 2, 25, fw.CHUNK_ROWS, fw.CHUNK_ROWS + 1):  # scalar loop, partial tiles, one chunk, two
        a, c, r = queries(n, seed=n)
        got = rom.predict(a, c, r)
        assert got[0].shape == got[1].shape == (n,)
        assert_close(got, reference_predict(rom, a, c, r))
    grid = rom.predict(np.linspace(-5, 15, 300)[:, None], 0.02, np.geomspace(2e5, 2e6, 40)[None, :])
    assert grid[0].shape == (300, 40)
    cl, cd = rom.predict(np.array(5.0), np.array(0.02), np.array(5e5))
    assert type(cl) is float and type(cd) is float
    assert (cl, cd) == pytest.approx(rom.predict(5.0, 0.02, 5e5), abs=EXACT)


def test_threads_and_chunking_do_not_change_results(monkeypatch):
    rom, _ = random_rom(6, width=48, re_coupling="linear")
    a, c, r = queries(50001)
    stack = rom.forward.stacked
    one = stack.predict(a, c, r, rom.physics, rom.positive_drag, threads=1)
    monkeypatch.setattr(fw, "ROWS_PER_THREAD_MIN", 1000)
    for threads in (2, 3, 7):
        assert_close(stack.predict(a, c, r, rom.physics, rom.positive_drag, threads=threads), one, atol=1e-14)
    monkeypatch.setattr(fw, "CHUNK_ROWS", 700)
    assert_close(fw.StackedForward([rom.forward]).predict(a, c, r, rom.physics, rom.positive_drag), one, atol=1e-14)


def test_concurrent_predictions_agree_and_restore_the_blas_threads():
    from threadpoolctl import threadpool_info

    rom, _ = random_rom(7)
    a, c, r = queries(40000)
    before = [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]
    serial = rom.predict(a, c, r)
    with ThreadPoolExecutor(4) as pool:
        results = list(pool.map(lambda _: rom.predict(a, c, r), range(8)))
    for got in results:
        assert_close(got, serial, atol=1e-14)
    assert [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"] == before


def test_ensemble_is_the_mean_of_its_members():
    shifted = {**PHYSICS, "lift": {**PHYSICS["lift"], "a0": 5.7}}  # one member with its own physics fit
    members = [
        random_rom(10)[0],
        random_rom(11, width=24)[0],
        random_rom(12, re_coupling="linear")[0],
        random_rom(13, physics=shifted, positive_drag=False)[0],
    ]
    a, c, r = queries(9000)
    stack = fw.StackedForward([m.forward for m in members])
    cl, cd = stack.predict(a, c, r, [m.physics for m in members], [m.positive_drag for m in members])
    each = [m.predict(a, c, r) for m in members]
    np.testing.assert_allclose(cl, np.mean([e[0] for e in each], axis=0), rtol=0, atol=EXACT)
    np.testing.assert_allclose(cd, np.mean([e[1] for e in each], axis=0), rtol=0, atol=EXACT)
    raw = np.column_stack([a, c, np.log(r), members[0].physics.predict(a, c, r)[0]])
    per_member = stack.residuals(raw)
    assert per_member.shape == (4, 9000, 2)
    np.testing.assert_allclose(per_member[1], reference_batch(members[1].forward, raw), rtol=0, atol=EXACT)
    with pytest.raises(ValueError, match="share depth and activation"):
        fw.StackedForward([members[0].forward, random_rom(14, depth=3)[0].forward])
    with pytest.raises(ValueError, match="one positive_drag flag per member"):
        stack.predict(a, c, r, members[0].physics, [True, True])


@pytest.mark.parametrize("overrides", SHAPES)
def test_float32_path_within_its_stated_tolerance(overrides):
    rom, _ = random_rom(8, **overrides)
    a, c, r = queries(20000)
    cl, cd = fw.StackedForward([rom.forward], dtype=np.float32).predict(a, c, r, rom.physics, rom.positive_drag)
    ref_cl, ref_cd = rom.predict(a, c, r)
    assert np.abs(cl - ref_cl).max() <= F32_CL
    assert np.abs(cd - ref_cd).max() <= F32_CD_REL * max(np.abs(ref_cd).max(), 1.0)


def test_float32_path_on_the_golden_fixture():
    rom = golden_rom()
    a, c, r = queries(20000, seed=2)
    cl, cd = fw.StackedForward([rom.forward], dtype=np.float32).predict(a, c, r, rom.physics, rom.positive_drag)
    ref_cl, ref_cd = rom.predict(a, c, r)
    assert np.abs(cl - ref_cl).max() <= F32_CL
    assert (np.abs(cd - ref_cd) / np.abs(ref_cd)).max() <= F32_CD_REL


def test_saturating_activations_stay_finite_and_quiet():
    for activation in ("sigmoid", "silu", "tanh", "softplus"):
        rom, _ = random_rom(9, weight_scale=300.0, activation=activation, positive_drag=False)  # beyond exp's range
        a, c, r = queries(3000)
        with np.errstate(all="raise", under="ignore"):  # NumPy ignores underflow by default
            fast = rom.predict(a, c, r)
        assert np.isfinite(fast[0]).all() and np.isfinite(fast[1]).all()
        np.testing.assert_allclose(fast[0], reference_predict(rom, a, c, r)[0], rtol=1e-12, atol=1e-9)


def test_memory_of_a_million_queries_is_bounded():
    rom = golden_rom()
    a, c, r = queries(1_000_000)
    tracemalloc.start()
    try:
        base = tracemalloc.get_traced_memory()[0]
        cl, cd = rom.predict(a, c, r)
        peak = tracemalloc.get_traced_memory()[1] - base
    finally:
        tracemalloc.stop()
    # the two 8 MB outputs plus the input check's boolean masks (1 MB each) and chunk buffers (~1 MB per thread)
    assert peak < 40e6, f"peak {peak / 1e6:.1f} MB"
    assert cl.shape == cd.shape == (1_000_000,)


def test_models_pickle_and_load_warm_up_leaves_nothing_shared():
    rom = golden_rom()
    clone = pickle.loads(pickle.dumps(rom))
    a, c, r = queries(6000)
    assert_close(clone.predict(a, c, r), rom.predict(a, c, r), atol=0.0)


def test_every_tile_shape_equals_the_reference_maps():
    """The batch kernel's register tiles: widths padded to whole tiles of outputs (5, 13, 49), one or two outputs per
    branch, depths 0-3, stacks of members of different widths, in both dtypes, against the whole-array formula."""
    for depth, widths in ((0, (4,)), (1, (5,)), (2, (13, 49)), (3, (49, 5, 32))):
        members = [
            random_rom(40 + i, width=w, depth=depth, re_coupling="linear" if i % 2 else "input")[0].forward
            for i, w in enumerate(widths)
        ]
        raw = np.column_stack([*queries(999, seed=depth)[:2], np.linspace(9.0, 18.0, 999), np.linspace(-1, 2, 999)])
        want = np.stack([reference_batch(m, raw) for m in members])
        for dtype, atol in ((np.float64, EXACT), (np.float32, 2e-4)):
            stack = fw.StackedForward(members, dtype=dtype)
            assert stack.width % 4 == 0 and stack.width >= max(widths) * (depth > 0)
            got = stack.residuals(raw, threads=1)
            scale = np.maximum(np.abs(want).max(axis=1, keepdims=True), 1.0)  # float32: relative to each output
            np.testing.assert_allclose(got / scale, want / scale, rtol=0, atol=atol)


def test_batch_dtype_of_a_model_and_an_ensemble_can_be_switched():
    from aerorom.rom.ensemble import PIROMEnsemble

    rom, _ = random_rom(15)
    ensemble = PIROMEnsemble([rom, random_rom(16)[0]])
    ensemble.outside = "extrapolate"
    a, c, r = queries(10000)
    for model in (rom, ensemble):
        exact = model.predict(a, c, r)
        assert model.batch_dtype == "float64"
        model.batch_dtype = "float32"
        fast = model.predict(a, c, r)
        assert model.batch_dtype == "float32"
        assert np.abs(fast[0] - exact[0]).max() <= F32_CL and not np.array_equal(fast[0], exact[0])
        assert np.abs(fast[1] / exact[1] - 1).max() <= F32_CD_REL
        assert model.predict(5.0, 0.02, 5e5) == pytest.approx(exact_single := model._predict_valid(5.0, 0.02, 5e5))
        assert type(exact_single[0]) is float  # single queries stay on the float64 kernel
        for bad in ("float16", "double-ish", None):
            with pytest.raises(ValueError, match="batch dtype .* is not one of float64, float32"):
                model.batch_dtype = bad
        model.batch_dtype = np.float64
        assert_close(model.predict(a, c, r), exact, atol=0.0)


def test_reused_scratch_gives_the_same_results_after_short_chunks():
    """Per-thread scratch is reused across calls; a shorter last chunk's views overlap the full-chunk layout."""
    shifted = {**PHYSICS, "lift": {**PHYSICS["lift"], "a0": 5.7}}
    members = [random_rom(30)[0], random_rom(31, physics=shifted)[0]]  # distinct physics: one input block each
    stack = fw.StackedForward([m.forward for m in members])
    physics, flags = [m.physics for m in members], [m.positive_drag for m in members]
    full, tile = stack.chunk_rows, stack.tile
    # last chunks of 37 rows and of a whole number of tiles less than a full chunk, between full ones
    for n in (full + 37, full, 2 * full - 3 * tile, full, 5, full):
        a, c, r = queries(n, seed=n)
        cl, cd = stack.predict(a, c, r, physics, flags, threads=1)
        each = [m.predict(a, c, r) for m in members]
        np.testing.assert_allclose(cl, np.mean([e[0] for e in each], axis=0), rtol=0, atol=EXACT)
        np.testing.assert_allclose(cd, np.mean([e[1] for e in each], axis=0), rtol=0, atol=EXACT)


def test_a_forked_child_predicts_large_batches():
    """A child forked after the parent started the worker threads gets its own pool (else it would wait forever)."""
    import multiprocessing

    rom = golden_rom()  # load starts the batch path's worker threads
    a, c, r = queries(3 * fw.ROWS_PER_THREAD_MIN)
    expected = rom.predict(a, c, r)
    with multiprocessing.get_context("fork").Pool(1) as pool:
        got = pool.apply_async(rom.predict, (a, c, r)).get(timeout=120)
    assert_close(got, expected, atol=1e-14)


def test_every_activation_a_model_may_name_is_implemented_by_training_and_both_inference_paths():
    from aerorom.rom import kernels
    from aerorom.rom.features import ACTIVATION_NAMES
    from aerorom.rom.network import ACTIVATIONS

    names = set(ACTIVATION_NAMES)
    assert set(ACTIVATIONS) == names and set(fw.NUMPY_ACTIVATIONS) == names and set(kernels.ACTIVATION_CODES) == names
