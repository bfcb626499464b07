"""PI-ROM: NumPy inference equals torch, physical invariants, save/load, deterministic training.

Fixtures (``data``, ``rom``) are in tests/rom/conftest.py; bad queries, model files and configs:
tests/rom/test_robustness.py."""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pandas as pd
import pytest
import torch

from aerorom.rom import PIROM
from aerorom.rom.config import ModelConfig
from aerorom.rom.features import feature_names
from aerorom.rom.train import build_network, fit_pirom, predict_torch
from tests.helpers.synthetic import TINY


def _torch_network(rom):
    net = build_network(ModelConfig(**rom.config))
    net.load_state_dict({k: torch.from_numpy(v) for k, v in rom.state.items()})
    return net


@pytest.mark.parametrize(
    "overrides",
    [
        {},
        {"lift_input": False, "positive_drag": False},
        {"activation": "silu", "linear_layers": 3},
        {"activation": "softplus", "depth": 1, "inputs": ["alpha_deg", "log_re"]},
        {"activation": "sigmoid", "depth": 0, "linear_layers": 1},
        {"re_coupling": "linear"},
        {"activation": "relu", "width": 5},
        {"re_coupling": "linear", "lift_input": False, "positive_drag": False, "linear_layers": 2},
        {"lift_cl_phys": True},
        {"lift_cl_phys": True, "lift_input": False, "re_coupling": "linear", "lbfgs_steps": 10},
    ],
)
def test_numpy_path_equals_torch_model(data, overrides):
    model = fit_pirom(*data, {**TINY, "epochs": 20, **overrides}, seed=1, progress=False)[0]
    a = np.linspace(-8.0, 18.0, 27)
    c = np.linspace(0.0, 0.05, 27)
    r = np.geomspace(2e5, 2e6, 27)
    cl_t, cd_t = predict_torch(_torch_network(model), model, a, c, r)
    cl_n, cd_n = model.predict(a, c, r, outside="extrapolate")  # the grid spans beyond the tiny training box
    np.testing.assert_allclose(cl_n, cl_t, rtol=0, atol=1e-6)
    np.testing.assert_allclose(cd_n, cd_t, rtol=0, atol=1e-6)
    for i in (0, 13, 26):  # the scalar fast path agrees with the batched one
        cl_s, cd_s = model.predict(float(a[i]), float(c[i]), float(r[i]), outside="extrapolate")
        assert cl_s == pytest.approx(cl_n[i], abs=1e-12) and cd_s == pytest.approx(cd_n[i], abs=1e-12)


@pytest.mark.slow
def test_residual_beats_physics_floor(data):
    train, val = data
    physics = fit_pirom(train, val, {**TINY, "residual": False}, seed=0, progress=False)[0]
    trained = fit_pirom(train, val, {**TINY, "epochs": 400}, seed=0, progress=False)[0]
    assert trained.metrics["val_cl_mae"] < 0.5 * physics.metrics["val_cl_mae"]
    assert trained.metrics["val_objective"] < physics.metrics["val_objective"]


def test_lift_rises_with_alpha_and_camber_in_attached_range(rom):
    a = np.linspace(-4.0, 8.0, 49)
    for camber in (0.0, 0.01, 0.03):
        for re in (3e5, 6e5, 1e6):
            cl, _ = rom.predict(a, camber, re, outside="extrapolate")
            assert np.all(np.diff(cl) > 0), (camber, re)
    c = np.linspace(0.0, 0.04, 21)
    for alpha in (-2.0, 2.0, 6.0):
        cl, _ = rom.predict(alpha, c, 6e5, outside="extrapolate")
        assert np.all(np.diff(cl) > 0), alpha


def test_drag_positive_on_dense_grid_with_constraint(rom):
    aa, cc, rr = np.meshgrid(np.linspace(-20, 30, 51), np.linspace(-0.05, 0.1, 16), np.geomspace(1e4, 1e8, 17))
    _, cd = rom.predict(aa, cc, rr, outside="extrapolate")  # far beyond the envelope too: positivity is structural
    assert cd.shape == aa.shape and np.all(cd > 0)


def test_broadcasting_and_scalar_types(rom):
    cl, cd = rom.predict(np.linspace(0, 5, 6)[:, None], np.array([0.0, 0.02]), 5e5)
    assert cl.shape == cd.shape == (6, 2)
    cl_s, cd_s = rom.predict(5.0, 0.02, 5e5)
    assert isinstance(cl_s, float) and cl_s == pytest.approx(cl[5, 1], abs=1e-12)
    assert rom.predict(np.float64(5.0), 0.02, 5e5)[0] == pytest.approx(cl_s, abs=1e-12)
    assert rom.predict(5, 0.02, 500000)[0] == pytest.approx(cl_s, abs=1e-12)


def test_in_envelope_uses_training_ranges(rom, data):
    train, _ = data
    assert rom.envelope["re"] == (train["re"].min(), train["re"].max())
    assert rom.in_envelope(2.0, 0.02, 6e5) is True
    assert rom.in_envelope(2.0, 0.02, 1e7) is False
    assert rom.in_envelope(40.0, 0.02, 6e5) is False
    flags = rom.in_envelope(np.array([0.0, 2.0, 50.0]), 0.02, np.array([6e5, 1e7, 6e5]))
    assert flags.tolist() == [True, False, False]


def test_the_simulations_adapter_answers_what_predict_clip_answers_and_counts_nothing(rom):
    from aerorom.simulation.aero import RomAero

    aero = RomAero(rom)
    a, c = np.meshgrid(np.linspace(-20.0, 30.0, 11), np.linspace(-0.01, 0.08, 4), indexing="ij")
    r = np.full(a.shape, 2e6)  # mostly outside: clipped by the adapter before the ROM is asked
    want = rom.predict(a, c, r, outside="clip")
    rom.outside_count = 0
    got = aero.coefficients(a, c, r)
    np.testing.assert_array_equal(got[0], want[0])
    np.testing.assert_array_equal(got[1], np.maximum(want[1], 1e-5))
    assert rom.outside_count == 0  # the controller counts outside queries itself
    assert aero.point(3.0, 0.02, 5e5) == pytest.approx(rom.predict(3.0, 0.02, 5e5), abs=1e-15)


def test_save_load_round_trip(rom, tmp_path):
    rom.save(tmp_path / "m")
    loaded = PIROM.load(tmp_path / "m")
    a, c, r = np.linspace(-5, 15, 41), 0.015, 7e5
    for got, want in zip(loaded.predict(a, c, r, outside="extrapolate"), rom.predict(a, c, r, outside="extrapolate")):
        np.testing.assert_array_equal(got, want)
    assert loaded.envelope == rom.envelope and loaded.metrics == rom.metrics and loaded.config == rom.config
    meta = json.loads((tmp_path / "m" / "meta.json").read_text())
    assert set(meta) >= {"config", "scalers", "physics", "envelope", "metrics"}
    assert meta["physics"]["lift"]["a0"] == pytest.approx(rom.physics.to_dict()["lift"]["a0"])


def test_physics_only_model_round_trip(data, tmp_path):
    model = fit_pirom(*data, {**TINY, "residual": False}, seed=0, progress=False)[0]
    assert model.network is None
    model.save(tmp_path / "p")
    loaded = PIROM.load(tmp_path / "p")
    assert loaded.predict(3.0, 0.02, 6e5) == model.physics.predict_scalar_log(3.0, 0.02, math.log(6e5))


@pytest.mark.slow
def test_training_is_deterministic_for_a_seed(data):
    first, h1 = fit_pirom(*data, {**TINY, "epochs": 40, "batch_size": 32}, seed=7, progress=False)
    second, h2 = fit_pirom(*data, {**TINY, "epochs": 40, "batch_size": 32}, seed=7, progress=False)
    other, _ = fit_pirom(*data, {**TINY, "epochs": 40, "batch_size": 32}, seed=8, progress=False)
    for key, value in first.state.items():
        np.testing.assert_array_equal(value, second.state[key])
    assert h1.equals(h2) and first.metrics == second.metrics
    assert any(not np.array_equal(v, other.state[k]) for k, v in first.state.items())


def test_physics_cl_feeds_only_the_branches_that_ask_for_it():
    from aerorom.rom.features import branch_columns

    names = feature_names(["alpha_deg", "camber", "log_re"], lift_input=False, lift_cl_phys=True)
    assert names == ["alpha_deg", "camber", "log_re", "cl_phys"]
    assert branch_columns(names, "input", lift_cl_phys=True, drag_cl_phys=False) == ([0, 1, 2, 3], [0, 1, 2], None)
    assert branch_columns(names, "linear", lift_cl_phys=False, drag_cl_phys=True) == ([0, 1], [0, 1, 3], 2)


def test_lbfgs_phase_fits_tighter_than_adam_alone(data):
    train, _ = data
    adam, h_adam = fit_pirom(train, None, {**TINY, "epochs": 30}, seed=0, progress=False)
    both, h_both = fit_pirom(train, None, {**TINY, "epochs": 30, "lbfgs_steps": 40}, seed=0, progress=False)
    assert h_both["epoch"].max() == 70 and h_both["lr"].iloc[-1] != h_both["lr"].iloc[-1]  # NaN lr: L-BFGS rows
    np.testing.assert_array_equal(h_both.loc[h_both["epoch"] <= 30, "train_loss"], h_adam["train_loss"])
    assert h_both["train_loss"].iloc[-1] < 0.7 * h_adam["train_loss"].iloc[-1]
    assert both.metrics["train_cl_mae"] < adam.metrics["train_cl_mae"]


def test_lbfgs_phase_recovers_from_an_overshooting_first_step():
    # loss p^2 from p = 0.1: L-BFGS's first trial step (length 1 along -g/|g|) lands on p = -0.9, 81x the loss; the
    # line search must shorten it. With torch's default evaluation budget it could not, and every step kept t = 0.
    from aerorom.rom.train import _LbfgsPhase

    module = torch.nn.Module()
    module.p = torch.nn.Parameter(torch.tensor([0.1], dtype=torch.float64))
    phase = _LbfgsPhase(module, lambda: module.p.square().sum(), weight_decay=0.0)
    phase.run(1)
    assert abs(module.p.item()) < 0.1
    for _ in range(5):
        phase.run(1)
    assert abs(module.p.item()) < 1e-6


def test_huber_loss_keeps_a_few_wild_points_from_pulling_the_fit(data):
    # XFOIL's post-stall scatter, exaggerated: a few CL values thrown off by 0.5. The mse fit bends towards them
    # everywhere around; the huber fit (linear tail) stays closer to the clean polars elsewhere.
    train, val = data
    wild = train.copy()
    hit = wild.sample(n=max(3, len(wild) // 50), random_state=0).index
    wild.loc[hit, "cl"] += 0.5
    clean = train.drop(hit)
    cfg = {**TINY, "epochs": 200}
    errors = {}
    for loss in ("mse", "huber"):
        rom, _ = fit_pirom(wild, None, {**cfg, "loss": loss, "huber_delta": 0.05}, seed=0, progress=False)
        cl, _ = rom.predict(clean["alpha_deg"].to_numpy(), clean["camber"].to_numpy(), clean["re"].to_numpy())
        errors[loss] = float(np.abs(cl - clean["cl"].to_numpy()).mean())
    assert errors["huber"] < 0.8 * errors["mse"], errors


def test_training_runs_on_one_thread_and_restores_the_callers_setting():
    from aerorom.rom.train import one_torch_thread

    before = torch.get_num_threads()
    with pytest.raises(RuntimeError, match="inside"):
        with one_torch_thread():
            assert torch.get_num_threads() == 1
            raise RuntimeError("inside")
    assert torch.get_num_threads() == before


@pytest.mark.slow
def test_refit_with_val_keeps_held_out_val_metrics(data):
    train, val = data
    plain = fit_pirom(train, val, {**TINY, "epochs": 60}, seed=0, progress=False)[0]
    refit = fit_pirom(train, val, {**TINY, "epochs": 60, "refit_with_val": True}, seed=0, progress=False)[0]
    assert refit.metrics["val_objective"] == plain.metrics["val_objective"]
    assert refit.metrics["refit_n"] == len(train) + len(val)
    assert refit.envelope["re"] == (min(train["re"].min(), val["re"].min()), max(train["re"].max(), val["re"].max()))


def test_physics_only_refit_fits_the_baseline_on_train_plus_val(data):
    train, val = data
    config = {**TINY, "residual": False}
    held_out = fit_pirom(train, val, config, seed=0, progress=False)[0]
    refit = fit_pirom(train, val, {**config, "refit_with_val": True}, seed=0, progress=False)[0]
    both = fit_pirom(pd.concat([train, val], ignore_index=True), None, config, seed=0, progress=False)[0]
    assert refit.metrics["val_objective"] == held_out.metrics["val_objective"]
    a, c, r = np.array([2.0, 8.0]), np.array([0.02, 0.04]), np.array([5e5, 1e6])
    refit.outside = both.outside = held_out.outside = "extrapolate"  # Re 1e6 lies beyond the held-out fit's box
    np.testing.assert_allclose(refit.predict(a, c, r), both.predict(a, c, r), rtol=0, atol=1e-12)
    assert not np.allclose(refit.predict(a, c, r), held_out.predict(a, c, r), rtol=0, atol=1e-9)


def test_pickle_and_threads_give_the_same_predictions(rom):
    import pickle
    from concurrent.futures import ThreadPoolExecutor

    queries = [
        (float(a), float(c), float(r))
        for a, c, r in zip(np.linspace(-5, 15, 200), np.linspace(0, 0.04, 200), np.geomspace(3e5, 1e6, 200))
    ]
    rom = copy.deepcopy(rom)  # the session model stays as it is
    rom.outside = "extrapolate"  # the sweep runs beyond the tiny training box; the policy travels with the pickle
    serial = [rom.predict(*q) for q in queries]
    clone = pickle.loads(pickle.dumps(rom))
    assert [clone.predict(*q) for q in queries] == serial
    with ThreadPoolExecutor(4) as pool:  # no shared scratch state: concurrent queries agree
        for _ in range(5):
            assert list(pool.map(lambda q: rom.predict(*q), queries)) == serial
