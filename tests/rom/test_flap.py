"""A flapped section's PI-ROM: thin-airfoil flap theory in the baseline, flap deflection as an input, the keyword
``predict(alpha_deg=..., re=..., flap_deg=...)`` with its errors, and the envelope in the flap angle."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aerorom.rom.baseline import PhysicsBaseline, flap_effectiveness
from aerorom.rom.config import ModelConfig
from aerorom.rom.pirom import PIROM
from aerorom.rom.query import OutsideEnvelope
from aerorom.rom.train import fit_pirom
from tests.helpers.synthetic import TINY, TRUE_FLAP, TRUE_FLAP_DRAG, synthetic_flapped_polars, synthetic_polars

HINGE = TRUE_FLAP["hinge_x"]


@pytest.fixture(scope="module")
def flapped():
    """(train, val) flapped polars, val the flap 5 deg polars, and a TINY PI-ROM on them."""
    df = synthetic_flapped_polars()
    val = df[df["flap_deg"] == 5.0]
    train = df.drop(val.index)
    cfg = {**TINY, "name": "tiny_flap", "inputs": ["alpha_deg", "flap_deg", "log_re"]}
    return train, val, fit_pirom(train, val, cfg, seed=0, progress=False, hinge_x=HINGE)[0]


def test_flap_effectiveness_is_thin_airfoil_theory():
    # tau = 1 - (theta - sin theta) / pi with cos theta = 2E - 1: E = 0.25 gives theta = 120 deg, E = 0.5 gives 90
    assert flap_effectiveness(0.75) == pytest.approx(1 - (2 * math.pi / 3 - math.sqrt(3) / 2) / math.pi, rel=1e-14)
    assert flap_effectiveness(0.75) == pytest.approx(0.609, abs=5e-4)
    assert flap_effectiveness(0.5) == pytest.approx(0.5 + 1 / math.pi, rel=1e-14)
    with pytest.raises(ValueError, match="hinge_x=1.2 must lie inside the chord"):
        flap_effectiveness(1.2)


def test_the_zero_lift_angle_shifts_by_minus_tau_delta():
    """With eta = 1 the baseline is thin-airfoil theory: d(alpha_0)/d(delta) = -tau exactly."""
    params = {
        "attached_alpha_deg": [-2.0, 8.0],
        "flap": {"hinge_x": HINGE},
        "lift": {"a0": 2 * math.pi, "a1": 0.0, "b0": math.radians(-3.0), "eta": 1.0},
        "drag": {k: 0.0 for k in TRUE_FLAP_DRAG},
    }
    baseline = PhysicsBaseline.from_dict(params)
    tau = flap_effectiveness(HINGE)
    for delta in (-10.0, 5.0, 20.0):
        alpha0 = -3.0 - tau * delta  # [deg]
        cl, _ = baseline.predict(np.array([alpha0, alpha0 + 1.0]), delta, 1e6)
        assert cl[0] == pytest.approx(0.0, abs=1e-12)
        assert cl[1] == pytest.approx(2 * math.pi * math.radians(1.0), rel=1e-12)  # the slope is 2 pi a radian


def test_the_flapped_fit_recovers_slope_effectiveness_and_drag():
    baseline = PhysicsBaseline((-4.0, 11.0), HINGE)
    df = synthetic_flapped_polars(nonlinear=0.0)
    baseline.fit(df["alpha_deg"], df["flap_deg"], df["re"], df["cl"], df["cd"])
    fitted = baseline.to_dict()
    for key in ("a0", "a1", "b0", "eta"):
        assert fitted["lift"][key] == pytest.approx(TRUE_FLAP[key], rel=1e-8, abs=1e-10), key
    for key, value in TRUE_FLAP_DRAG.items():
        assert fitted["drag"][key] == pytest.approx(value, rel=1e-6, abs=1e-9), key
    assert baseline.eta == pytest.approx(TRUE_FLAP["eta"], rel=1e-8)
    assert PhysicsBaseline.from_dict(fitted).to_dict() == fitted  # the saved form reads back unchanged


def test_a_flapped_model_answers_the_keyword_call_as_the_positional_one(flapped):
    _, _, rom = flapped
    assert rom.inputs == ("alpha_deg", "flap_deg", "re")
    assert rom.physics.eta == pytest.approx(TRUE_FLAP["eta"], rel=0.1)  # the fit's range sees some of the stall term
    assert rom.predict(alpha_deg=4.0, re=5e5, flap_deg=7.5) == rom.predict(4.0, 7.5, 5e5)
    a = np.array([0.0, 4.0, 8.0])
    cl, cd = rom.predict(alpha_deg=a, re=5e5, flap_deg=np.array([-5.0, 0.0, 15.0]))
    assert cl.shape == cd.shape == (3,) and np.all(cd > 0)
    low, high = rom.predict(alpha_deg=4.0, re=5e5, flap_deg=-5.0), rom.predict(alpha_deg=4.0, re=5e5, flap_deg=15.0)
    assert high[0] > low[0] + 0.5  # a trailing-edge-down flap adds lift (eta tau a0 ~ 0.7 a radian of flap)


def test_a_flapped_model_rejects_camber_and_a_missing_flap_naming_them(flapped):
    _, _, rom = flapped
    with pytest.raises(TypeError, match=r"flapped section, its camber is the section's own: query it with predict\("):
        rom.predict(alpha_deg=4.0, camber=0.02, re=5e5)
    with pytest.raises(TypeError, match="flap_deg missing"):
        rom.predict(alpha_deg=4.0, re=5e5)
    with pytest.raises(TypeError, match="flap_deg given twice"):
        rom.predict(4.0, 5.0, 5e5, flap_deg=5.0)
    with pytest.raises(TypeError, match="flap_deg must be a real number"):
        rom.predict(alpha_deg=4.0, re=5e5, flap_deg="5")
    with pytest.raises(ValueError, match=r"flap_deg=60.0 is not a valid query: must be finite and within \[-45, 45\]"):
        rom.predict(alpha_deg=4.0, re=5e5, flap_deg=60.0)


def test_a_naca_model_rejects_a_flap_angle(rom):
    with pytest.raises(TypeError, match="flap_deg is not an input of this model"):
        rom.predict(alpha_deg=4.0, re=5e5, flap_deg=5.0)
    assert rom.predict(alpha_deg=4.0, camber=0.02, re=5e5) == rom.predict(4.0, 0.02, 5e5)


def test_the_envelope_bounds_the_flap_angle(flapped):
    _, _, rom = flapped
    assert rom.envelope["flap_deg"] == (-10.0, 20.0)  # the training flaps (5 deg is validation, inside)
    with pytest.raises(OutsideEnvelope, match=r"flap_deg=25 outside \[-10, 20\]"):
        rom.predict(alpha_deg=4.0, re=5e5, flap_deg=25.0)
    clipped = rom.predict(alpha_deg=4.0, re=5e5, flap_deg=25.0, outside="clip")
    assert clipped == rom.predict(alpha_deg=4.0, re=5e5, flap_deg=20.0)
    assert math.isnan(rom.predict(alpha_deg=4.0, re=5e5, flap_deg=25.0, outside="nan")[0])
    assert list(rom.in_envelope(4.0, np.array([-10.0, 20.0, 20.5]), 5e5)) == [True, True, False]


def test_a_flapped_model_saves_and_loads_with_its_flap_theory(flapped, tmp_path):
    train, _, rom = flapped
    loaded = PIROM.load(rom.save(tmp_path / "flap"))
    assert loaded.inputs == rom.inputs and loaded.physics.tau == pytest.approx(flap_effectiveness(HINGE))
    a, d, r = (train[k].to_numpy(float) for k in ("alpha_deg", "flap_deg", "re"))
    np.testing.assert_array_equal(loaded.predict(a, d, r)[0], rom.predict(a, d, r)[0])


def test_training_on_a_flapped_table_needs_the_hinge_and_the_flap_input():
    df = synthetic_flapped_polars()
    cfg = {**TINY, "inputs": ["alpha_deg", "flap_deg", "log_re"]}
    with pytest.raises(ValueError, match=r"need the flap hinge_x \(dataset.coordinate_section.hinge_x\)"):
        fit_pirom(df, None, cfg, seed=0, progress=False)
    with pytest.raises(ValueError, match=r"name camber, but the training data are a flapped section's \(flap_deg\)"):
        fit_pirom(df, None, TINY, seed=0, progress=False, hinge_x=HINGE)
    with pytest.raises(ValueError, match=r"name flap_deg, but the training data are a NACA family's \(camber\)"):
        fit_pirom(synthetic_polars(), None, cfg, seed=0, progress=False)


def test_the_separated_band_weighs_less_only_where_asked():
    """Rows below separated_below_deg weigh separated_weight: a corrupted band pulls the fit far less."""
    df = synthetic_flapped_polars(alphas=tuple(np.arange(-8.0, 12.5, 1.0)))
    band = df["alpha_deg"] < -2.0
    corrupted = df.assign(cl=np.where(band, df["cl"] + 0.3 * np.sign(np.sin(7 * df["flap_deg"] + 1)), df["cl"]))
    cfg = {**TINY, "inputs": ["alpha_deg", "flap_deg", "log_re"], "attached_alpha_min_deg": -2.0}
    above = df[~band]
    errors = {}
    for weight in (1.0, 0.02):
        rom = fit_pirom(
            corrupted,
            None,
            {**cfg, "separated_below_deg": -2.0, "separated_weight": weight},
            0,
            progress=False,
            hinge_x=HINGE,
        )[0]
        cl, _ = rom.predict(*(above[k].to_numpy(float) for k in ("alpha_deg", "flap_deg", "re")))
        errors[weight] = float(np.abs(cl - above["cl"]).mean())
    assert errors[0.02] < 0.7 * errors[1.0], errors


@pytest.mark.parametrize("weight", [0.0, 1.5])
def test_separated_weight_outside_zero_to_one_is_a_config_error(weight):
    with pytest.raises(ValueError, match=rf"model.separated_weight must be in \(0, 1\], got {weight}"):
        ModelConfig(separated_weight=weight)


def test_a_model_is_scored_only_on_its_own_kind_of_table(flapped, rom):
    """Positionally a camber would be read as a flap angle: evaluation refuses the mix-up, naming both."""
    from aerorom.rom.evaluation import predictions

    train, _, flap_rom = flapped
    with pytest.raises(ValueError, match=r"queries are \['alpha_deg', 'camber', 're'\], the model's inputs"):
        predictions(flap_rom, synthetic_polars())
    with pytest.raises(ValueError, match=r"queries are \['alpha_deg', 'flap_deg', 're'\], the model's inputs"):
        predictions(rom, train)
