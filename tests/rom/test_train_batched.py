"""Training several members side by side (stacked weights), the float32 Adam phase, the converged-L-BFGS stop and the
patience stop of a held-out run: each must leave the model it would be without the shortcut (or say how it differs).

Fixture ``data`` (synthetic polars split by Re) is in tests/rom/conftest.py."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from aerorom.rom.config import ModelConfig
from aerorom.rom.network import StackedNetworks
from aerorom.rom.train import build_network, fit_ensemble, fit_pirom
from tests.helpers.synthetic import TINY


@pytest.mark.parametrize(
    "overrides",
    [
        {},
        {"re_coupling": "linear", "linear_layers": 2},
        {"depth": 0, "lift_input": False},
        {"activation": "silu", "lift_cl_phys": True},
    ],
)
def test_stacked_networks_compute_each_members_network_and_write_back_its_state(overrides):
    cfg = ModelConfig(**{**TINY, **overrides})
    members = []
    for seed in (0, 1, 2):
        torch.manual_seed(seed)
        members.append(build_network(cfg))
    n_features = 1 + max(max(members[0].lift_columns), max(members[0].drag_columns)).item()
    x = torch.randn(3, 17, n_features, dtype=torch.float64, generator=torch.Generator().manual_seed(0))
    stack = StackedNetworks(members)
    with torch.no_grad():
        out = stack(x)
        for e, member in enumerate(members):
            torch.testing.assert_close(out[e], member(x[e]), rtol=1e-13, atol=1e-13)
        before = [{k: v.clone() for k, v in m.state_dict().items()} for m in members]
        for p in stack.parameters():
            p.mul_(2.0)
    stack.write_to(members)
    for member, old in zip(members, before):
        state = member.state_dict()
        assert state.keys() == old.keys()  # the keys inference reads
        for key in old:
            torch.testing.assert_close(state[key], 2.0 * old[key], rtol=0, atol=0)


@pytest.mark.slow
def test_members_trained_together_equal_each_trained_alone(data):
    train, val = data
    cfg = {**TINY, "epochs": 40, "batch_size": 64, "lbfgs_steps": 10, "eval_every": 5, "selection": "fixed"}
    together, _ = fit_ensemble(train, val, {**cfg, "ensemble_size": 3, "ensemble_workers": 1}, seed=4, progress=False)
    for seed, member in zip((4, 5, 6), together.members):
        alone, _ = fit_pirom(train, val, cfg, seed=seed, progress=False)
        for key in alone.state:
            np.testing.assert_allclose(member.state[key], alone.state[key], rtol=1e-9, atol=1e-12)
        assert member.metrics["val_objective"] == pytest.approx(alone.metrics["val_objective"], rel=1e-9)


@pytest.mark.slow
def test_patience_stops_the_held_out_run_and_selects_the_same_epoch(data):
    train, val = data
    cfg = {**TINY, "epochs": 300, "eval_every": 5, "selection": "smoothed"}
    whole, h_whole = fit_pirom(train, val, cfg, seed=0, progress=False)
    best = whole.metrics["best_epoch"]
    # the longest stretch without a new smoothed minimum before the run's lowest one: a patience beyond it stops
    # after that minimum, and the selection reads the same curve up to there
    val_loss, epochs = h_whole["val_loss"].to_numpy(), h_whole["epoch"].to_numpy()
    smooth = np.array([val_loss[max(0, i - 4) : i + 1].mean() for i in range(len(val_loss))])
    lowest = int(np.argmin(smooth))
    stall = max(epochs[i] - epochs[int(np.argmin(smooth[: i + 1]))] for i in range(lowest + 1))
    patience = int(stall) + 10
    assert epochs[lowest] + patience < 300, "the test needs a minimum well before the end of the schedule"
    stopped, h_stopped = fit_pirom(train, val, {**cfg, "patience": patience}, seed=0, progress=False)
    assert h_stopped["epoch"].max() < h_whole["epoch"].max()
    assert stopped.metrics["best_epoch"] == best
    for key in whole.state:
        np.testing.assert_array_equal(stopped.state[key], whole.state[key])


def test_lbfgs_weights_do_not_depend_on_how_often_the_run_is_checked(data):
    # the L-BFGS phase runs from check to check in one call: the iterates must be those of one call per iteration
    train, _ = data
    cfg = {**TINY, "epochs": 20, "lbfgs_steps": 60}
    weights = [fit_pirom(train, None, {**cfg, "eval_every": k}, seed=0, progress=False)[0].state for k in (1, 7)]
    for key in weights[0]:
        np.testing.assert_array_equal(weights[1][key], weights[0][key])


@pytest.mark.slow
def test_lbfgs_phase_ends_once_converged(data):
    train, _ = data
    cfg = {**TINY, "epochs": 30, "lbfgs_steps": 400, "eval_every": 10}
    _, h_all = fit_pirom(train, None, cfg, seed=0, progress=False)
    _, h_tol = fit_pirom(train, None, {**cfg, "lbfgs_tolerance": 1e-2}, seed=0, progress=False)
    assert h_all["epoch"].max() == 430
    assert 30 < h_tol["epoch"].max() < 430
    assert h_tol["selected"].iloc[-1]  # no validation: the last state is kept
    # stopped where the objective was still falling by >= 1 % per check: a looser fit than the whole phase
    assert h_tol["train_loss"].iloc[-1] > h_all["train_loss"].iloc[-1]


def test_float32_adam_phase_fits_like_float64_and_saves_float64_weights(data):
    train, val = data
    cfg = {**TINY, "epochs": 150}
    f64, _ = fit_pirom(train, val, cfg, seed=0, progress=False)
    f32, _ = fit_pirom(train, val, {**cfg, "dtype": "float32"}, seed=0, progress=False)
    assert all(v.dtype == np.float64 for v in f32.state.values())
    assert f32.metrics["train_cl_mae"] == pytest.approx(f64.metrics["train_cl_mae"], rel=0.1)
    assert f32.metrics["train_cd_mae"] == pytest.approx(f64.metrics["train_cd_mae"], rel=0.1)
    assert f32.metrics["train_cl_mae"] != f64.metrics["train_cl_mae"]  # really another arithmetic


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        ({"dtype": "float16"}, "model.dtype"),
        ({"patience": -1}, "model.patience"),
        ({"lbfgs_tolerance": -1e-3}, "model.lbfgs_tolerance"),
    ],
)
def test_bad_training_settings_name_the_key(overrides, key):
    with pytest.raises(ValueError, match=key.replace(".", r"\.")):
        ModelConfig(**{**TINY, **overrides})
