"""Queries outside the envelope: never answered unannounced (``predict(..., outside=...)``, default ``raise``)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from aerorom.rom import PIROM
from aerorom.rom.ensemble import PIROMEnsemble
from aerorom.rom.query import OUTSIDE_POLICIES, OutsideEnvelope
from aerorom.rom.train import fit_pirom
from tests.helpers.synthetic import synthetic_polars

torch.set_num_threads(1)

TINY = {"name": "tiny", "width": 8, "depth": 2, "epochs": 60, "lr": 0.01, "eval_every": 5}
# the audit's case: alpha 89 deg, camber 10 % (CL 8.3, L/D 19,000 were returned silently)
FAR = (89.0, 0.1, 5e5)


@pytest.fixture(scope="module")
def models():
    df = synthetic_polars()
    val = df[df["re"] == 5e5]
    train = df.drop(val.index)
    members = [fit_pirom(train, val, TINY, seed=s, progress=False)[0] for s in (0, 1)]
    return {"pirom": members[0], "ensemble": PIROMEnsemble(members, seeds=[0, 1])}


@pytest.fixture(params=["pirom", "ensemble"])
def rom(request, models):
    model = models[request.param]
    model.outside, model.outside_count = "raise", 0
    return model


def _inside_point(rom) -> tuple[float, float, float]:
    (a0, a1), (c0, c1), (r0, r1) = (rom.envelope[k] for k in ("alpha_deg", "camber", "re"))
    return 0.5 * (a0 + a1), 0.5 * (c0 + c1), math.sqrt(r0 * r1)


def test_a_query_outside_the_envelope_is_refused_by_default_naming_input_value_and_envelope(rom):
    (a0, a1), (c0, c1) = rom.envelope["alpha_deg"], rom.envelope["camber"]
    with pytest.raises(OutsideEnvelope, match=rf"alpha_deg=89 outside \[{a0:g}, {a1:g}\], camber=0.1 outside"):
        rom.predict(*FAR)
    inside = _inside_point(rom)
    alphas = np.array([inside[0], 89.0, inside[0], 60.0])
    with pytest.raises(OutsideEnvelope, match=r"2 of 4 queries lie outside.*first: alpha_deg=89 outside"):
        rom.predict(alphas, inside[1], inside[2])
    assert isinstance(OutsideEnvelope("x"), ValueError)  # callers catching ValueError keep working
    assert rom.outside_count == 0  # nothing was answered
    assert c0 <= inside[1] <= c1


def test_nan_policy_answers_inside_queries_and_marks_the_others(rom):
    inside = _inside_point(rom)
    alphas = np.array([inside[0], 89.0, inside[0] - 1.0, -60.0])
    cl, cd = rom.predict(alphas, inside[1], inside[2], outside="nan")
    assert np.isnan(cl).tolist() == np.isnan(cd).tolist() == [False, True, False, True]
    ref_cl, ref_cd = rom.predict(alphas[[0, 2]], inside[1], inside[2])
    np.testing.assert_allclose(cl[[0, 2]], ref_cl, rtol=0, atol=1e-12)
    np.testing.assert_allclose(cd[[0, 2]], ref_cd, rtol=0, atol=1e-12)
    assert all(math.isnan(v) for v in rom.predict(*FAR, outside="nan"))
    assert rom.outside_count == 3  # the count says how many answers were not the model's own


def test_clip_policy_answers_at_the_nearest_envelope_point_like_coefficients(rom):
    (a0, a1), (c0, c1) = rom.envelope["alpha_deg"], rom.envelope["camber"]
    clipped = rom.predict(a1, c1, FAR[2])
    assert rom.predict(*FAR, outside="clip") == pytest.approx(clipped, abs=1e-12)
    assert rom.coefficients(*FAR) == pytest.approx(clipped, abs=1e-12)
    arrays = rom.predict(np.array([89.0, -89.0]), np.array([0.1, -0.1]), FAR[2], outside="clip")
    low = rom.predict(a0, c0, FAR[2])
    np.testing.assert_allclose(arrays[0], [clipped[0], low[0]], rtol=0, atol=1e-12)
    np.testing.assert_allclose(arrays[1], [clipped[1], low[1]], rtol=0, atol=1e-12)
    assert rom.outside_count == 4


def test_extrapolate_policy_gives_the_network_answer_on_every_path(rom):
    alphas = np.linspace(-30.0, 30.0, 25)  # the batch path (> 6 queries) and the scalar one must agree
    cl, cd = rom.predict(alphas, 0.03, 2e6, outside="extrapolate")
    assert np.isfinite(cl).all() and np.isfinite(cd).all()
    for i in (0, 12, 24):
        assert rom.predict(float(alphas[i]), 0.03, 2e6, outside="extrapolate") == pytest.approx(
            (cl[i], cd[i]), abs=1e-12
        )
    assert rom.outside_count == int(np.count_nonzero(~rom.in_envelope(alphas, 0.03, 2e6))) + 3


def test_the_default_policy_is_a_setting_of_the_model_and_a_bad_one_is_named(rom):
    rom.outside = "nan"
    assert all(math.isnan(v) for v in rom.predict(*FAR))
    with pytest.raises(
        ValueError, match=r"outside='ignore' is not a policy.*\['raise', 'clip', 'nan', 'extrapolate'\]"
    ):
        rom.predict(*FAR, outside="ignore")
    with pytest.raises(ValueError, match="outside='clamp' is not a policy"):
        rom.predict(*_inside_point(rom), outside="clamp")  # refused where it would not matter too
    with pytest.raises(ValueError, match="outside='clamp' is not a policy"):
        rom.predict(np.full(8, _inside_point(rom)[0]), 0.02, _inside_point(rom)[2], outside="clamp")
    with pytest.raises(ValueError, match="outside='warn' is not a policy"):
        rom.outside = "warn"
    assert rom.outside == "nan" and set(OUTSIDE_POLICIES) == {"raise", "clip", "nan", "extrapolate"}


@pytest.mark.parametrize("policy", OUTSIDE_POLICIES)
def test_invalid_queries_are_errors_under_every_policy(rom, policy):
    # NaN, inf and camber in percent are not operating points at all: no policy turns them into an answer
    for args, name in (
        ((math.nan, 0.02, 5e5), "alpha_deg"),
        ((5.0, 2.0, 5e5), "camber"),
        ((5.0, 0.02, math.inf), "re"),
    ):
        with pytest.raises(ValueError, match=f"{name}=.* is not a valid query"):
            rom.predict(*args, outside=policy)
        with pytest.raises(ValueError, match=f"{name}=.* is not a valid query"):
            rom.predict(*(np.full(8, v) for v in args), outside=policy)


def test_the_policy_survives_save_and_load_as_the_safe_default(models, tmp_path):
    model = models["pirom"]
    model.outside = "extrapolate"
    model.save(tmp_path / "m")
    loaded = PIROM.load(tmp_path / "m")
    assert loaded.outside == "raise"  # a setting of the session, not of the file: a loaded model starts safe
    with pytest.raises(OutsideEnvelope):
        loaded.predict(*FAR)
