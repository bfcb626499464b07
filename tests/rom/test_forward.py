"""The NumPy evaluator (``forward.Network``, every inference path) computes what a plain loop over the saved
state computes, and what the torch network computes: one model or a seed ensemble, a single query or a batch.
No timing assertions (benchmarks/rom_speed.py times it)."""

from __future__ import annotations

import json
import math
import pickle
import tracemalloc
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest
import torch
from scipy.special import expit

from aerorom.rom import PIROM
from aerorom.rom import forward as fw
from aerorom.rom.baseline import PhysicsBaseline
from aerorom.rom.config import ModelConfig
from aerorom.rom.ensemble import PIROMEnsemble
from aerorom.rom.features import apply_residuals, branch_columns, feature_names
from aerorom.rom.train import build_network, predict_torch

torch.set_num_threads(1)
GOLDEN = Path(__file__).resolve().parents[2] / "tests" / "fixtures" / "rom_golden"
EXACT = 1e-12  # the evaluator against the plain loop (absolute; CL ~1, CD ~0.01)
TYPICAL = {"alpha_deg": (4.0, 6.0), "camber": (0.02, 0.015), "log_re": (13.3, 0.5), "cl_phys": (0.45, 0.6)}
PHYSICS = {
    "attached_alpha_deg": [-5.0, 10.0],
    "lift": {"a0": 6.1, "a1": 4.0, "b0": -0.002, "b1": -1.1},
    "drag": {"g0": 0.02, "g1": 0.03, "g2": -0.001, "k0": 0.008, "k1": -0.05},
}
ENVELOPE = {"alpha_deg": (-5.0, 15.0), "camber": (0.0, 0.05), "re": (2e5, 1e6)}
# the activations as plain functions of one array (forward.ACTIVATIONS work in place)
PLAIN_ACTIVATIONS = {
    "tanh": np.tanh,
    "sigmoid": expit,
    "silu": lambda h: h * expit(h),
    "softplus": lambda h: np.logaddexp(0.0, h),
    "relu": lambda h: np.maximum(h, 0.0),
}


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


def reference_batch(rom: PIROM, raw: np.ndarray) -> np.ndarray:
    """(N, 2) residuals of raw features (N, 4: alpha_deg, camber, ln Re, CL_phys): the network as torch runs it,
    a plain loop over the saved state (standardise, each branch's layers, de-standardise)."""
    cfg, s, state = rom.config, rom.scalers, rom.state
    names = s["feature_names"]
    x = (raw[:, [fw.RAW_FEATURES.index(n) for n in names]] - s["feature_mean"]) / s["feature_std"]
    columns = branch_columns(names, cfg["re_coupling"], cfg.get("lift_cl_phys", False), cfg["lift_input"])
    out = []
    for i, (prefix, cols) in enumerate(zip(("lift", "drag"), columns)):
        h = x[:, cols]
        layers = sorted({int(k.split(".")[1]) for k in state if k.startswith(prefix + ".")})
        for j, layer in enumerate(layers):
            h = h @ state[f"{prefix}.{layer}.weight"].T + state[f"{prefix}.{layer}.bias"]
            h = PLAIN_ACTIVATIONS[cfg["activation"]](h) if j < cfg["depth"] else h
        y = h[:, 0] if columns[2] is None else h[:, 0] + x[:, columns[2]] * h[:, 1]
        out.append(y * s["target_std"][i] + s["target_mean"][i])
    return np.column_stack(out)


def reference_predict(rom: PIROM, a, c, r):
    cl_phys, cd_phys = rom.physics.predict(a, c, r)
    raw = np.column_stack([a, c, np.log(r), cl_phys])
    return apply_residuals(cl_phys, cd_phys, reference_batch(rom, raw), rom.positive_drag)


def per_row(model, a, c, r):
    rows = [model.predict(float(x), float(y), float(z)) for x, y, z in zip(a, c, r)]
    return np.array([p[0] for p in rows]), np.array([p[1] for p in rows])


def assert_close(got, want, atol=EXACT):
    np.testing.assert_allclose(got[0], want[0], rtol=0, atol=atol)
    np.testing.assert_allclose(got[1], want[1], rtol=0, atol=atol)


SHAPES = [
    {},  # iteration2's architecture at width 32
    {"width": 48, "re_coupling": "linear"},  # tuned's architecture
    {"width": 48, "depth": 3, "lift_cl_phys": True},  # the wing model's architecture
    {"width": 5, "activation": "relu"},
    {"activation": "silu", "linear_layers": 3},
    {"activation": "softplus", "depth": 1, "inputs": ["alpha_deg", "log_re"]},
    {"activation": "sigmoid", "depth": 3, "width": 12},
    {"activation": "sigmoid", "depth": 0, "linear_layers": 1},
    {"re_coupling": "linear", "lift_input": False, "positive_drag": False, "linear_layers": 2},
    {"lift_cl_phys": True, "re_coupling": "linear", "depth": 4, "width": 16},
]


@pytest.mark.parametrize("overrides", SHAPES)
def test_every_path_equals_the_plain_loop_and_torch_on_random_models(overrides):
    rom, net = random_rom(3, **overrides)
    a, c, r = queries(3 * fw.CHUNK_ROWS + 17)  # several chunks and a short last one
    batch = rom.predict(a, c, r)
    assert_close(batch, reference_predict(rom, a, c, r))
    assert_close((batch[0][:300], batch[1][:300]), per_row(rom, a[:300], c[:300], r[:300]))  # the float path
    assert_close(batch, predict_torch(net, rom, a, c, r), atol=1e-10)  # torch: other rounding of the scalers


def test_the_golden_fixture_predicts_what_it_recorded_on_every_path():
    rom = golden_rom()
    a, c, r = queries(20000, seed=5)
    batch = rom.predict(a, c, r)
    assert_close(batch, reference_predict(rom, a, c, r))
    assert_close((batch[0][:500], batch[1][:500]), per_row(rom, a[:500], c[:500], r[:500]))
    golden = json.loads((GOLDEN / "golden.json").read_text())
    qa, qc, qr = (np.array(col, dtype=float) for col in zip(*golden["queries"]))
    big = [np.tile(q, 1000) for q in (qa, qc, qr)]  # the golden queries inside a large (chunked) batch
    cl, cd = rom.predict(*big)
    np.testing.assert_allclose(cl.reshape(1000, -1), np.broadcast_to(golden["cl"], (1000, len(qa))), rtol=0, atol=EXACT)
    np.testing.assert_allclose(cd.reshape(1000, -1), np.broadcast_to(golden["cd"], (1000, len(qa))), rtol=0, atol=1e-14)
    singles = per_row(rom, qa, qc, qr)
    np.testing.assert_allclose(singles[0], golden["cl"], rtol=0, atol=EXACT)
    np.testing.assert_allclose(singles[1], golden["cd"], rtol=0, atol=1e-14)


def test_small_batches_broadcasting_and_empty_input():
    rom, _ = random_rom(5)
    for n in (0, 1, 2, 25, fw.CHUNK_ROWS, fw.CHUNK_ROWS + 1):
        a, c, r = queries(n, seed=n)
        got = rom.predict(a, c, r)
        assert got[0].shape == got[1].shape == (n,)
        assert_close(got, reference_predict(rom, a, c, r))
    grid = rom.predict(np.linspace(-5, 15, 300)[:, None], 0.02, np.geomspace(2e5, 2e6, 40)[None, :])
    assert grid[0].shape == (300, 40)
    cl, cd = rom.predict(np.array(5.0), np.array(0.02), np.array(5e5))
    assert type(cl) is float and type(cd) is float
    assert (cl, cd) == pytest.approx(rom.predict(5.0, 0.02, 5e5), abs=EXACT)


ENSEMBLES = [
    {"width": 64, "depth": 3, "lift_cl_phys": True},  # the wing ensemble's architecture
    {"width": 48, "re_coupling": "linear"},
    {"activation": "sigmoid", "width": 12, "positive_drag": False},
    {"activation": "relu", "depth": 0, "linear_layers": 1},
]


@pytest.mark.slow
@pytest.mark.parametrize("overrides", ENSEMBLES)
def test_an_ensemble_is_the_mean_of_its_members_on_every_path(overrides):
    members = [random_rom(40 + i, **overrides)[0] for i in range(5)]
    ensemble = PIROMEnsemble(members)
    ensemble.outside = "extrapolate"
    a, c, r = queries(2 * fw.CHUNK_ROWS + 33, seed=1)
    each = [reference_predict(m, a, c, r) for m in members]
    want = np.mean([e[0] for e in each], axis=0), np.mean([e[1] for e in each], axis=0)
    assert_close(ensemble.predict(a, c, r), want)
    got = per_row(ensemble, a[:200], c[:200], r[:200])
    assert type(ensemble.predict(5.0, 0.02, 5e5)[0]) is float
    assert_close(got, (want[0][:200], want[1][:200]))


def test_members_with_their_own_physics_average_their_own_predictions():
    shifted = {**PHYSICS, "lift": {**PHYSICS["lift"], "a0": 5.7}}
    members = [random_rom(60)[0], random_rom(61, physics=shifted)[0], random_rom(62)[0]]
    ensemble = PIROMEnsemble(members)
    ensemble.outside = "extrapolate"
    assert ensemble.physics is None  # no one baseline: each member's network sees its own physics CL
    a, c, r = queries(3000, seed=4)
    each = [reference_predict(m, a, c, r) for m in members]
    want = np.mean([e[0] for e in each], axis=0), np.mean([e[1] for e in each], axis=0)
    assert_close(ensemble.predict(a, c, r), want)
    assert_close(per_row(ensemble, a[:50], c[:50], r[:50]), (want[0][:50], want[1][:50]))


def test_members_of_other_shapes_are_refused():
    with pytest.raises(ValueError, match="members must share one architecture"):
        PIROMEnsemble([random_rom(70)[0], random_rom(71, depth=3)[0]])
    with pytest.raises(ValueError, match="must share depth, width, activation and re_coupling"):
        fw.Network([(m.config, m.scalers, m.state) for m in (random_rom(72)[0], random_rom(73, width=8)[0])])


def test_saturating_activations_stay_finite_and_quiet():
    for activation in ("sigmoid", "silu", "tanh", "softplus"):
        rom, _ = random_rom(9, weight_scale=300.0, activation=activation, positive_drag=False)  # beyond exp's range
        a, c, r = queries(3000)
        with np.errstate(all="raise", under="ignore"):  # NumPy ignores underflow by default
            got = rom.predict(a, c, r)
        assert np.isfinite(got[0]).all() and np.isfinite(got[1]).all()
        np.testing.assert_allclose(got[0], reference_predict(rom, a, c, r)[0], rtol=1e-12, atol=1e-9)


def test_the_exp_based_tanh_matches_numpys_everywhere_without_warnings():
    rng = np.random.default_rng(3)
    magnitudes = np.concatenate([np.geomspace(5e-324, 1.7e308, 20001), rng.uniform(0.0, 25.0, 20001), [0.0, 1.0]])
    x = np.concatenate([magnitudes, -magnitudes, [np.inf, -np.inf, np.nan, -0.0]])
    want = np.tanh(x)
    with np.errstate(all="raise", under="ignore"):  # NumPy ignores underflow by default
        got = fw.tanh(x, out=np.empty_like(x))
    finite = np.isfinite(x)
    assert np.max(np.abs(got[finite] - want[finite])) <= 4.5e-16  # two ulp of 1
    assert np.array_equal(got[~finite], want[~finite], equal_nan=True)  # +-1 at +-inf, NaN at NaN
    assert np.array_equal(np.signbit(got), np.signbit(want))  # -0 stays -0, every sign as np.tanh's
    assert np.all(np.abs(got[~np.isnan(x)]) <= 1.0)
    h = x.reshape(2, -1).copy()
    assert fw.tanh(h, out=h) is h and np.array_equal(h.ravel(), got, equal_nan=True)  # in place, as the layers call it
    small = x[:: x.size // (fw.EXP_TANH_MIN_SIZE // 2)]  # a single query's layer: np.tanh itself
    assert small.size < fw.EXP_TANH_MIN_SIZE
    assert np.array_equal(fw.tanh(small, out=np.empty_like(small)), np.tanh(small), equal_nan=True)


@pytest.mark.slow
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
    # the two 8 MB outputs plus the input check's boolean masks (1 MB each) and one chunk's arrays
    assert peak < 40e6, f"peak {peak / 1e6:.1f} MB"
    assert cl.shape == cd.shape == (1_000_000,)


@pytest.mark.slow
def test_models_pickle_and_concurrent_callers_get_the_same_answers():
    rom = golden_rom()
    ensemble = PIROMEnsemble([random_rom(90 + i, activation="silu")[0] for i in range(2)])
    ensemble.outside = "extrapolate"
    a, c, r = queries(6000)
    for model in (rom, ensemble):
        serial = model.predict(a, c, r)
        assert_close(pickle.loads(pickle.dumps(model)).predict(a, c, r), serial, atol=0.0)
        with ThreadPoolExecutor(4) as pool:
            for got in pool.map(lambda _, m=model: m.predict(a, c, r), range(6)):
                assert_close(got, serial, atol=0.0)
            singles = list(zip(a[:100].tolist(), c[:100].tolist(), r[:100].tolist()))
            want = [model.predict(*q) for q in singles]
            assert list(pool.map(lambda q, m=model: m.predict(*q), singles)) == want


def test_every_activation_a_model_may_name_is_implemented_by_training_and_inference():
    from aerorom.rom.features import ACTIVATION_NAMES
    from aerorom.rom.network import ACTIVATIONS

    assert set(ACTIVATIONS) == set(ACTIVATION_NAMES) == set(fw.ACTIVATIONS) == set(PLAIN_ACTIVATIONS)


def test_a_physics_only_model_and_ensemble_answer_their_baseline():
    physics = PhysicsBaseline.from_dict(PHYSICS)
    rom = PIROM(asdict(ModelConfig(name="physics", residual=False)), physics, ENVELOPE)
    ensemble = PIROMEnsemble([rom, rom])
    a, c, r = np.linspace(-4.0, 14.0, 50), 0.02, 5e5
    want = physics.predict(a, c, r)
    for model in (rom, ensemble):
        assert model.network is None
        assert_close(model.predict(a, c, r), want, atol=1e-15)
        scalar = physics.predict_scalar_log(5.0, 0.02, math.log(5e5))
        assert model.predict(5.0, 0.02, 5e5) == pytest.approx(scalar, abs=1e-15)
    assert not math.isnan(rom.predict(5.0, 0.02, 5e5)[0])
