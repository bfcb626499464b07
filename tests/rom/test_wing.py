"""The wing model type on a slice of the committed wing data: envelope, drag positivity and CL continuity on a dense
grid, the seed ensemble (mean of its members, save/load round trip, single-query path, members trained in parallel, one
held-out member scoring it), robust selection and determinism."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
from omegaconf import OmegaConf

from aerorom.data.tables import read_table
from aerorom.rom import PIROM
from aerorom.rom.config import ModelConfig, as_model_config
from aerorom.rom.ensemble import MANIFEST_FILE, PIROMEnsemble, load_model
from aerorom.rom.evaluation import drag_positivity, evaluate, lift_continuity
from aerorom.rom.train import fit_ensemble, fit_pirom, select_check

# its module fixtures are built once: its tests stay on one xdist worker (scripts/test.sh: --dist loadgroup)
pytestmark = pytest.mark.xdist_group("wing")

torch.set_num_threads(1)
ROOT = Path(__file__).resolve().parents[2]
WING = ROOT / "data" / "processed" / "wing"
# the committed wing ensemble's settings, made small enough for a test (a few seconds per fit)
SMALL = {
    "width": 12,
    "depth": 2,
    "epochs": 30,
    "lbfgs_steps": 10,
    "batch_size": 256,
    "lr": 0.01,
    "eval_every": 5,
    "ensemble_workers": 1,
}


def _wing_cfg(**overrides) -> dict:
    cfg = OmegaConf.to_container(OmegaConf.load(ROOT / "conf" / "model" / "wing.yaml"))
    assert isinstance(cfg, dict)
    cfg.pop("defaults", None)
    return {**cfg, **SMALL, **overrides}


def _slice(df):
    """Cambers 1-4 %, Re 2.4e5-1.25e6: still into stall, a fraction of the points."""
    return df[df["camber"].between(0.01, 0.04) & df["re"].between(2.4e5, 1.25e6)].reset_index(drop=True)


@pytest.fixture(scope="module")
def splits():
    return tuple(_slice(read_table(WING, s)) for s in ("train", "val", "test"))


@pytest.fixture(scope="module")
def members(splits):
    train, val, _ = splits
    return [fit_pirom(train, val, _wing_cfg(), seed=s, progress=False)[0] for s in (0, 1, 2)]


@pytest.fixture(scope="module")
def ensemble(members):
    return PIROMEnsemble(members, seeds=[0, 1, 2])


def test_wing_config_is_valid_and_fixed_length():
    cfg = as_model_config(_wing_cfg())
    assert cfg.selection == "fixed" and cfg.ensemble_size >= 1 and cfg.re_coupling == "input"


@pytest.mark.slow
@pytest.mark.parametrize("model", ["member", "ensemble"])
def test_envelope_inside_and_outside(members, ensemble, splits, model):
    rom = members[0] if model == "member" else ensemble
    train = splits[0]
    assert rom.envelope["alpha_deg"] == (train["alpha_deg"].min(), train["alpha_deg"].max())
    assert rom.envelope["camber"] == (0.01, 0.04)
    mid = (5.0, 0.025, 5e5)
    assert rom.in_envelope(*mid) is True
    for outside in ((25.0, 0.025, 5e5), (5.0, 0.05, 5e5), (5.0, 0.025, 2e6), (5.0, 0.0, 5e5)):
        assert rom.in_envelope(*outside) is False
    flags = rom.in_envelope(np.array([5.0, 25.0]), np.array([0.025, 0.025]), np.array([5e5, 5e5]))
    assert flags.tolist() == [True, False]
    # outside queries are answered at the nearest envelope point
    assert rom.coefficients(25.0, 0.025, 5e5) == pytest.approx(rom.predict(rom.envelope["alpha_deg"][1], 0.025, 5e5))
    with pytest.raises(ValueError):
        rom.predict(float("nan"), 0.02, 5e5)


@pytest.mark.slow
@pytest.mark.parametrize("model", ["member", "ensemble"])
def test_positive_drag_and_continuous_lift_on_dense_grid(members, ensemble, model):
    rom = members[0] if model == "member" else ensemble
    pos = drag_positivity(rom, n_alpha=57, n_camber=13, n_re=13)
    assert pos["grid_cd_nonpositive"] == 0 and pos["grid_cd_min"] > 0
    cont = lift_continuity(rom, n_alpha=57, n_camber=13, n_re=13)
    assert cont["grid_cl_continuous"] == 1.0, cont
    assert cont["grid_cl_refine_ratio"] <= 0.75
    assert cont["grid_cl_jump_alpha_deg"] < 0.1


def test_continuity_check_predicts_only_the_finer_grids_midpoints_and_finds_the_same_jumps():
    """The finer grid's every other point is the base grid's, so only its midpoints are predicted; the refinement
    ratio is that of the whole finer grids predicted point by point."""

    class Bumpy:
        envelope = {"alpha_deg": (-5.0, 15.0), "camber": (0.0, 0.04), "re": (2e5, 1e6)}
        queries = 0

        def predict(self, a, c, r):
            a, c, r = (np.asarray(x, float) for x in (a, c, r))
            self.queries += a.size
            return np.sin(0.3 * a) + 40.0 * c**2 + 0.05 * np.log(r) * (a > 7.3), np.full_like(a, 0.01)

    rom, sizes = Bumpy(), (21, 5, 7)
    cont = lift_continuity(rom, *sizes)
    base = int(np.prod(sizes))
    assert rom.queries == base + sum(base // n * (n - 1) for n in sizes)  # the base grid, then the midpoints only
    ratios = []
    for axis, name in enumerate(("alpha_deg", "camber", "re")):
        finer = [2 * n - 1 if k == axis else n for k, n in enumerate(sizes)]
        grid = np.meshgrid(
            np.linspace(-5.0, 15.0, finer[0]),
            np.linspace(0.0, 0.04, finer[1]),
            np.geomspace(2e5, 1e6, finer[2]),
            indexing="ij",
        )
        whole = np.abs(np.diff(rom.predict(*grid)[0], axis=axis)).max()
        ratios.append(whole / cont[f"grid_cl_jump_{name}"])
    assert cont["grid_cl_refine_ratio"] == pytest.approx(max(ratios), rel=1e-12)


def test_continuity_check_flags_a_step():
    class Step:
        envelope = {"alpha_deg": (-5.0, 15.0), "camber": (0.0, 0.04), "re": (2e5, 1e6)}

        def predict(self, a, c, r):
            a = np.asarray(a, float)
            return 0.1 * a + 0.5 * (a > 7.3), np.full_like(a, 0.01)

    cont = lift_continuity(Step(), n_alpha=41, n_camber=5, n_re=5)
    assert cont["grid_cl_continuous"] == 0.0 and cont["grid_cl_refine_ratio"] > 0.9


@pytest.mark.slow  # its fixture trains three members (~9 s)
def test_ensemble_is_the_mean_of_its_members(members, ensemble):
    rng = np.random.default_rng(0)
    a, c, r = rng.uniform(-8, 20, 200), rng.uniform(0.01, 0.04, 200), np.exp(rng.uniform(np.log(2.4e5), 13.9, 200))
    assert len(ensemble.baselines) == 1  # trained on the same rows: one baseline, evaluated once for all
    cl, cd = ensemble.predict(a, c, r)
    outs = [m.predict(a, c, r) for m in members]
    np.testing.assert_allclose(cl, np.mean([o[0] for o in outs], axis=0), rtol=0, atol=1e-12)
    np.testing.assert_allclose(cd, np.mean([o[1] for o in outs], axis=0), rtol=1e-12)
    for k in range(0, 200, 37):  # the stacked single-query path gives the same numbers
        single = ensemble.predict(float(a[k]), float(c[k]), float(r[k]))
        assert isinstance(single[0], float)
        assert single == pytest.approx((cl[k], cd[k]), rel=1e-10, abs=1e-12)


@pytest.mark.slow  # its fixture trains three members (~9 s)
def test_ensemble_save_load_round_trip(ensemble, splits, tmp_path):
    folder = ensemble.save(tmp_path / "wing")
    manifest = json.loads((folder / MANIFEST_FILE).read_text())
    assert manifest["seeds"] == [0, 1, 2] and len(manifest["members"]) == 3
    assert all((folder / m / "meta.json").is_file() for m in manifest["members"])
    loaded = load_model(folder)
    assert isinstance(loaded, PIROMEnsemble) and loaded.envelope == ensemble.envelope
    test = splits[2]
    a, c, r = (test[k].to_numpy(float) for k in ("alpha_deg", "camber", "re"))
    np.testing.assert_array_equal(loaded.predict(a, c, r)[0], ensemble.predict(a, c, r)[0])
    assert loaded.predict(4.0, 0.02, 6e5) == ensemble.predict(4.0, 0.02, 6e5)
    assert isinstance(load_model(ensemble.save(tmp_path / "again") / manifest["members"][0]), PIROM)
    # a replaced member is detected
    other = tmp_path / "other"
    PIROM.load(folder / manifest["members"][1]).save(other)
    (folder / manifest["members"][0] / "weights.npz").write_bytes((other / "weights.npz").read_bytes())
    with pytest.raises(ValueError):
        load_model(folder)


@pytest.mark.slow
def test_fit_ensemble_metrics_and_determinism(splits):
    train, val, test = splits
    cfg = _wing_cfg(ensemble_size=2, epochs=10)
    first, _ = fit_ensemble(train, val, cfg, seed=5, progress=False)
    second, _ = fit_ensemble(train, val, cfg, seed=5, progress=False)
    assert first.seeds == [5, 6] and first.metrics["ensemble_size"] == 2
    assert first.metrics == second.metrics  # same seed, same process: identical
    assert evaluate(first, test) == evaluate(second, test)
    assert first.metrics["val_objective"] > 0


@pytest.mark.slow
def test_members_trained_side_by_side_equal_those_trained_one_after_another(splits):
    train, val, _ = splits
    # float64: in float32 the two summation orders' roundings grow apart through L-BFGS to ~1e-3 of the weights
    cfg = _wing_cfg(ensemble_size=2, epochs=10, dtype="float64", lbfgs_dtype="float64")
    one, _ = fit_ensemble(train, val, cfg, seed=3, progress=False)
    two, _ = fit_ensemble(train, val, {**cfg, "ensemble_workers": 2}, seed=3, progress=False)
    assert one.seeds == two.seeds == [3, 4]
    assert one.metrics == pytest.approx(two.metrics, rel=1e-9)
    # the same tasks (the members in one stacked pair) in this process or in a spawned worker
    for a, b in zip(one.members, two.members):
        assert a.state.keys() == b.state.keys()
        for key in a.state:
            np.testing.assert_allclose(a.state[key], b.state[key], rtol=1e-9, atol=1e-12)


@pytest.mark.slow
def test_a_fixed_schedule_ensemble_is_scored_by_one_held_out_member_and_trains_each_on_train_and_val(splits):
    train, val, _ = splits
    cfg = _wing_cfg(ensemble_size=3, epochs=10, dtype="float64", lbfgs_dtype="float64")
    ensemble, history = fit_ensemble(train, val, cfg, seed=5, progress=False)
    held_out, held_history = fit_pirom(train, val, {**cfg, "refit_with_val": False}, seed=5, progress=False)
    scores = {k: v for k, v in held_out.metrics.items() if k.startswith("val_")}
    assert {k: ensemble.metrics[k] for k in scores} == scores  # the first seed's held-out fit, as a sweep trial
    assert history.equals(held_history)
    full = pd.concat([train, val], ignore_index=True)
    last, _ = fit_pirom(full, None, {**cfg, "refit_with_val": False}, seed=7, progress=False)  # a member alone
    for key in last.state:
        np.testing.assert_allclose(ensemble.members[2].state[key], last.state[key], rtol=1e-9, atol=1e-12)
    assert ensemble.metrics["refit_n"] == len(full)


def test_a_bad_worker_count_or_an_ensemble_selected_on_val_is_refused():
    with pytest.raises(ValueError, match=r"model\.ensemble_workers"):
        as_model_config(_wing_cfg(ensemble_workers=-1))
    with pytest.raises(ValueError, match=r"model\.selection 'fixed'"):
        as_model_config(_wing_cfg(ensemble_size=2, selection="smoothed"))


def test_selection_modes():
    noisy = np.array([5.0, 3.0, 2.0, 1.5, 1.41, 1.40, 1.4001, 1.3999, 1.4002, 1.45, 1.5])
    assert select_check(noisy, "best") == 7
    assert select_check(noisy, "fixed") == len(noisy) - 1
    # the smoothed choice does not move when the plateau's last bits change (a different CPU)
    perturbed = noisy + np.array([0, 0, 0, 0, 0, 0, -2e-4, 2e-4, -3e-4, 0, 0])
    assert select_check(perturbed, "best") != select_check(noisy, "best")
    assert select_check(perturbed, "smoothed", 3, 0.02) == select_check(noisy, "smoothed", 3, 0.02)
    with pytest.raises(Exception, match="selection"):
        ModelConfig(selection="median")


def test_fixed_selection_keeps_the_last_state(splits):
    train, val, _ = splits
    rom, history = fit_pirom(train, val, _wing_cfg(epochs=12, lbfgs_steps=0, eval_every=4), seed=3, progress=False)
    assert history["selected"].tolist() == [False, False, True]
    assert rom.metrics["best_epoch"] == 12
