"""The seed ensemble runs on ``forward.StackedForward`` (the batch path's evaluator): its single-query path and the
fused batch path give the mean of the members' own predictions, float32 stays within the stated tolerance, and
the single-query paths are safe to call from several threads. No timing assertions."""

from __future__ import annotations

import math
import pickle
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from aerorom.rom import forward as fw
from aerorom.rom.ensemble import PIROMEnsemble, saved_envelope
from tests.rom.test_forward import ENVELOPE, EXACT, F32_CD_REL, F32_CL, PHYSICS, queries, random_rom


def in_envelope(n: int, seed: int = 0):
    """Random queries inside the random models' training envelope."""
    rng = np.random.default_rng(seed)
    (a0, a1), (c0, c1), (r0, r1) = (ENVELOPE[k] for k in ("alpha_deg", "camber", "re"))
    return rng.uniform(a0, a1, n), rng.uniform(c0, c1, n), np.exp(rng.uniform(math.log(r0), math.log(r1), n))


def member_mean(members, a, c, r):
    each = [m.predict(a, c, r) for m in members]
    return np.mean([e[0] for e in each], axis=0), np.mean([e[1] for e in each], axis=0)


ARCHITECTURES = [
    {"width": 64, "depth": 3, "lift_cl_phys": True},  # the wing model's architecture
    {"width": 48, "re_coupling": "linear"},
    {"activation": "sigmoid", "width": 12, "positive_drag": False},
    {"activation": "silu", "depth": 1},
    {"activation": "relu", "depth": 0, "linear_layers": 1},
]


@pytest.mark.parametrize("overrides", ARCHITECTURES)
def test_ensemble_paths_equal_the_mean_of_the_members(overrides):
    members = [random_rom(40 + i, **overrides)[0] for i in range(5)]
    ensemble = PIROMEnsemble(members)
    ensemble.outside = "extrapolate"  # compared over and beyond the envelope
    assert isinstance(ensemble._stack, fw.StackedForward) and ensemble._stack.n_members == 5
    a, c, r = queries(2 * fw.CHUNK_ROWS + 33, seed=1)  # several chunks and a short last one
    want = member_mean(members, a, c, r)
    fused = ensemble._stack.predict(a, c, r, ensemble.physics, ensemble.positive_drag)
    np.testing.assert_allclose(fused[0], want[0], rtol=0, atol=EXACT)
    np.testing.assert_allclose(fused[1], want[1], rtol=0, atol=EXACT)
    for i in range(0, 400, 7):  # the single-query path against the members' own scalar paths and the batch
        q = (float(a[i]), float(c[i]), float(r[i]))
        got = ensemble.predict(*q)
        assert type(got[0]) is float and type(got[1]) is float
        pairs = [m.predict(*q) for m in members]
        assert got[0] == pytest.approx(sum(p[0] for p in pairs) / 5, rel=0, abs=EXACT)
        assert got[1] == pytest.approx(sum(p[1] for p in pairs) / 5, rel=0, abs=EXACT)
        assert got == pytest.approx((fused[0][i], fused[1][i]), rel=0, abs=EXACT)


def test_stacked_single_equals_the_per_member_residuals():
    members = [random_rom(50 + i, width=16 + 8 * i, re_coupling="linear" if i % 2 else "input")[0] for i in range(3)]
    stack = fw.StackedForward([m.forward for m in members])
    a, c, r = queries(50, seed=3)
    cl_phys = members[0].physics.predict(a, c, r)[0]
    raw = np.column_stack([a, c, np.log(r), cl_phys])
    batch = stack.residuals(raw)  # (K, N, 2)
    for i in range(len(a)):
        got = stack.single(*raw[i].tolist())
        np.testing.assert_allclose(np.reshape(got, (3, 2)), batch[:, i], rtol=0, atol=EXACT)
        for k, m in enumerate(members):
            np.testing.assert_allclose(m.forward.single(*raw[i].tolist()), batch[k, i], rtol=0, atol=EXACT)


def test_members_with_their_own_physics_average_their_own_predictions():
    shifted = {**PHYSICS, "lift": {**PHYSICS["lift"], "a0": 5.7}}
    members = [random_rom(60)[0], random_rom(61, physics=shifted)[0], random_rom(62)[0]]
    ensemble = PIROMEnsemble(members)
    ensemble.outside = "extrapolate"  # compared over and beyond the envelope
    assert ensemble.physics is None and ensemble._stack is not None
    a, c, r = queries(6000, seed=4)
    want = member_mean(members, a, c, r)
    fused = ensemble._stack.predict(a, c, r, [m.physics for m in members], ensemble.positive_drag)
    np.testing.assert_allclose(fused[0], want[0], rtol=0, atol=EXACT)
    np.testing.assert_allclose(fused[1], want[1], rtol=0, atol=EXACT)
    for i in range(20):
        got = ensemble.predict(float(a[i]), float(c[i]), float(r[i]))
        assert got == pytest.approx((want[0][i], want[1][i]), rel=0, abs=EXACT)


@pytest.mark.parametrize("overrides", ARCHITECTURES[:3])
def test_float32_ensemble_within_the_stated_tolerance(overrides):
    members = [random_rom(70 + i, **overrides)[0] for i in range(5)]
    ensemble = PIROMEnsemble(members)
    ensemble.outside = "extrapolate"  # compared over and beyond the envelope
    a, c, r = in_envelope(30000, seed=5)
    exact = ensemble._stack.predict(a, c, r, ensemble.physics, ensemble.positive_drag)
    f32 = ensemble._stack.astype(np.float32)
    assert f32.dtype == np.float32 and ensemble._stack.astype(np.float64) is ensemble._stack
    cl, cd = f32.predict(a, c, r, ensemble.physics, ensemble.positive_drag)
    assert np.abs(cl - exact[0]).max() <= F32_CL
    assert np.abs(cd - exact[1]).max() <= F32_CD_REL * max(np.abs(exact[1]).max(), 1.0)
    assert not np.array_equal(cl, exact[0])  # it did run in float32
    q = (float(a[0]), float(c[0]), float(r[0]))  # the single-query path stays float64
    assert f32.single(q[0], q[1], math.log(q[2]), 0.3) == ensemble._stack.single(q[0], q[1], math.log(q[2]), 0.3)


def test_single_query_paths_are_thread_safe():
    """The single-query input vector is per thread: concurrent callers must not see each other's features."""
    rom = random_rom(80, width=48, re_coupling="linear")[0]
    ensemble = PIROMEnsemble([random_rom(81 + i)[0] for i in range(3)])
    ensemble.outside = "extrapolate"  # compared over and beyond the envelope
    a, c, r = queries(400, seed=6)
    qs = list(zip(a.tolist(), c.tolist(), r.tolist()))
    for model in (rom, ensemble):
        serial = [model.predict(*q) for q in qs]

        def run(offset, model=model):
            order = qs[offset:] + qs[:offset]
            return [model.predict(*q) for q in order], offset

        with ThreadPoolExecutor(4) as pool:
            for got, offset in pool.map(run, range(0, 400, 50)):
                assert got == serial[offset:] + serial[:offset]


def test_ensemble_pickles():
    ensemble = PIROMEnsemble([random_rom(90 + i, activation="silu")[0] for i in range(2)])
    ensemble.outside = "extrapolate"  # compared over and beyond the envelope
    clone = pickle.loads(pickle.dumps(ensemble))
    assert clone.predict(5.0, 0.02, 5e5) == ensemble.predict(5.0, 0.02, 5e5)
    a, c, r = queries(5000, seed=7)
    got = clone._stack.predict(a, c, r, clone.physics, clone.positive_drag)
    want = ensemble._stack.predict(a, c, r, ensemble.physics, ensemble.positive_drag)
    np.testing.assert_array_equal(got[0], want[0])


def test_saved_envelope_is_read_from_either_folder_without_the_weights(tmp_path):
    rom = random_rom(95)[0]
    ensemble = PIROMEnsemble([random_rom(96 + i)[0] for i in range(2)])
    assert saved_envelope(rom.save(tmp_path / "one")) == rom.envelope
    assert saved_envelope(ensemble.save(tmp_path / "two")) == ensemble.envelope
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "meta.json").write_text("{}")
    with pytest.raises(ValueError, match=r"bad/meta.json does not declare a model envelope"):
        saved_envelope(tmp_path / "bad")
