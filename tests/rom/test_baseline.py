"""Physics baselines: the least-squares fit recovers known parameters and rejects bad data clearly."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aerorom.rom.baseline import PhysicsBaseline
from tests.helpers.synthetic import TRUE_DRAG, TRUE_LIFT, synthetic_polars


def _fit(df, **kwargs):
    return PhysicsBaseline(**kwargs).fit(df["alpha_deg"], df["camber"], df["re"], df["cl"], df["cd"])


def test_fit_recovers_exact_parameters_without_nonlinearity():
    model = _fit(synthetic_polars(nonlinear=0.0))
    for key, value in TRUE_LIFT.items():
        assert model.to_dict()["lift"][key] == pytest.approx(value, rel=1e-8, abs=1e-10), key
    for key, value in TRUE_DRAG.items():
        assert model.to_dict()["drag"][key] == pytest.approx(value, rel=1e-6, abs=1e-9), key


def test_fit_recovers_parameters_from_noisy_data():
    model = _fit(synthetic_polars(nonlinear=0.0, noise=0.002, seed=3, alphas=np.arange(-5.0, 10.5, 0.5)))
    assert model.to_dict()["lift"]["a0"] == pytest.approx(TRUE_LIFT["a0"], rel=0.02)
    assert model.to_dict()["lift"]["b1"] == pytest.approx(TRUE_LIFT["b1"], rel=0.05)
    assert model.to_dict()["drag"]["g2"] == pytest.approx(TRUE_DRAG["g2"], rel=0.2)


def test_attached_range_keeps_stall_out_of_the_slope():
    df = synthetic_polars(nonlinear=3.0, alphas=np.arange(-5.0, 16.0, 1.0))
    narrow = _fit(df, attached_alpha_deg=(-5.0, 6.0))
    wide = _fit(df, attached_alpha_deg=(-5.0, 15.0))
    assert abs(narrow.to_dict()["lift"]["a0"] - TRUE_LIFT["a0"]) < abs(wide.to_dict()["lift"]["a0"] - TRUE_LIFT["a0"])
    assert narrow.to_dict()["lift"]["a0"] == pytest.approx(TRUE_LIFT["a0"], rel=0.02)


def test_predict_matches_scalar_path_and_round_trips():
    model = _fit(synthetic_polars())
    cl, cd = model.predict(np.array([3.0]), np.array([0.02]), np.array([6e5]))
    cl_s, cd_s = model.predict_scalar_log(3.0, 0.02, math.log(6e5))
    assert cl_s == pytest.approx(cl[0], abs=1e-15) and cd_s == pytest.approx(cd[0], abs=1e-15)
    clone = PhysicsBaseline.from_dict(model.to_dict())
    assert clone.predict_scalar_log(3.0, 0.02, math.log(6e5)) == (cl_s, cd_s)


@pytest.mark.parametrize("column", ["alpha_deg", "cl", "cd"])
def test_nan_in_fit_data_is_named(column):
    df = synthetic_polars()
    df.loc[5, column] = np.nan
    with pytest.raises(ValueError, match=column):
        _fit(df)


def test_unidentifiable_data_is_rejected():
    with pytest.raises(ValueError, match="two distinct camber"):
        _fit(synthetic_polars(cambers=(0.02,)))
    with pytest.raises(ValueError, match="two distinct Reynolds"):
        _fit(synthetic_polars(res=(5e5,)))
    with pytest.raises(RuntimeError, match="not fitted"):
        PhysicsBaseline().predict(1.0, 0.0, 1e6)
    with pytest.raises(ValueError, match="malformed physics"):
        PhysicsBaseline.from_dict({"attached_alpha_deg": [-5, 10], "lift": {}})
