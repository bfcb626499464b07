"""Robustness of the ROM layer: model files (torn, tampered, missing, corrupt, killed mid-save, byte-stable) and
queries (NaN, inf, wrong shapes, camber in percent, non-numeric), on a small real PI-ROM (tests/rom/conftest.py).

Issue 12 case -> test (module), for model files and queries:

- PIROM.save wrote the weights and meta.json as two writes: new weights beside old metadata loaded silently
    -> test_weights_not_matching_their_metadata_are_refused (the torn folder),
       test_saving_over_a_model_replaces_it_whole_and_leaves_no_temporary_folder (here)
- the weights file never byte-identical between runs (DVC sees a change)
    -> test_saved_model_folder_is_byte_identical_when_the_weights_are (here); across processes:
       test_saved_model_reproduces_golden_values (tests/rom/test_golden.py)
- Missing or corrupt meta.json / weights.npz -> test_load_errors_name_the_file,
    test_a_model_folder_missing_either_file_names_it, test_meta_json_without_its_keys_or_version_is_refused_naming_it,
    test_an_edited_digest_is_refused (here); ensembles: test_ensemble_save_load_round_trip (tests/rom/test_wing.py);
    a folder the simulator cannot use: test_rom_aero_loads_a_pirom_folder_and_refuses_an_empty_one
    (tests/simulation/test_aero.py)
- Queries: NaN, inf, camber in percent, negative Re, non-numeric -> test_bad_queries_raise_naming_the_argument,
    test_other_non_numeric_queries_name_the_argument (here)
- Queries: wrong shapes -> test_shape_mismatch_and_envelope_nan (here)
- Bad training inputs and configs -> test_bad_model_config_is_named, test_bad_training_data_is_named (here);
    baseline fits: test_nan_in_fit_data_is_named, test_unidentifiable_data_is_rejected (tests/rom/test_baseline.py)
- PIROM.predict outside the envelope returned the network's extrapolation unannounced (alpha 89 deg, camber 0.1:
    CL 8.3) -> the policy of predict(..., outside=raise|clip|nan|extrapolate), default raise, counted in
    outside_count, for the PI-ROM and its ensemble: test_a_query_outside_the_envelope_is_refused_by_default_naming_*,
    test_nan_policy_*, test_clip_policy_*, test_extrapolate_policy_*, test_the_default_policy_*,
    test_invalid_queries_are_errors_under_every_policy, test_the_policy_survives_save_and_load_* (here); the served
    model: test_registered_champion_predicts_like_pirom_load (tests/workflow/test_registry.py); the flag alone:
    test_in_envelope_uses_training_ranges (tests/rom/test_pirom.py), test_envelope_inside_and_outside
    (tests/rom/test_wing.py).
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from aerorom.rom import PIROM
from aerorom.rom.ensemble import PIROMEnsemble
from aerorom.rom.query import OUTSIDE_POLICIES, OutsideEnvelope
from aerorom.rom.train import fit_pirom
from tests.helpers.processes import stop, wait_until
from tests.helpers.synthetic import TINY


# ------------------------------------------------------------------------------------------------- queries
@pytest.mark.parametrize(
    "args, name",
    [
        ((float("nan"), 0.02, 5e5), "alpha_deg"),
        ((2.0, float("inf"), 5e5), "camber"),
        ((2.0, 0.02, float("nan")), "re"),
        ((2.0, 2.0, 5e5), "camber"),  # camber in percent instead of a fraction
        ((2.0, 0.02, -5e5), "re"),
        ((np.array([1.0, np.nan]), 0.02, 5e5), "alpha_deg"),
        ((1.0, np.array([0.0, np.inf]), 5e5), "camber"),
        ((1.0, 0.02, np.array([0.0])), "re"),
    ],
)
@pytest.mark.slow
def test_bad_queries_raise_naming_the_argument(rom, args, name):
    with pytest.raises(ValueError, match=name):
        rom.predict(*args)


def test_shape_mismatch_and_envelope_nan(rom):
    with pytest.raises(ValueError, match="do not broadcast"):
        rom.predict(np.zeros(3), np.zeros(2), 5e5)
    with pytest.raises(ValueError, match="alpha_deg"):
        rom.in_envelope(np.array([np.nan]), 0.0, 5e5)
    with pytest.raises(ValueError, match="non-finite"):
        rom.in_envelope(float("nan"), 0.0, 5e5)


@pytest.mark.parametrize(
    "args, name",
    [
        ((2.0, np.array([0.02, 4.0]), 5e5), "camber=4.0 .* fraction of chord"),
        ((2.0, 0.02, np.array([5e5, -np.inf])), "re=-inf"),
    ],
)
def test_other_non_numeric_queries_name_the_argument(rom, args, name):
    with pytest.raises(ValueError, match=name):
        rom.predict(*args)


# --------------------------------------------------------------------------------------------- model files
def test_load_errors_name_the_file(rom, tmp_path):
    with pytest.raises(FileNotFoundError, match="meta.json"):
        PIROM.load(tmp_path / "absent")
    rom.save(tmp_path / "m")
    (tmp_path / "m" / "meta.json").write_text('{"config": {},\n  oops\n}')
    with pytest.raises(ValueError, match=r"meta.json at line 2"):
        PIROM.load(tmp_path / "m")
    rom.save(tmp_path / "m")
    (tmp_path / "m" / "weights.npz").write_bytes(b"not an npz archive")
    with pytest.raises(ValueError, match="inconsistent: weights.npz does not match"):
        PIROM.load(tmp_path / "m")
    meta = json.loads((tmp_path / "m" / "meta.json").read_text())  # the digest of the bad bytes: read, refused
    meta["state_sha256"] = hashlib.sha256(b"not an npz archive").hexdigest()
    (tmp_path / "m" / "meta.json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=r"cannot read model state .*m/weights\.npz"):
        PIROM.load(tmp_path / "m")


def test_saved_model_folder_is_byte_identical_when_the_weights_are(tmp_path, rom):
    a = rom.save(tmp_path / "a")
    b = PIROM.load(a).save(tmp_path / "b")  # the same weights, from another object, into another folder
    assert (a / "weights.npz").read_bytes() == (b / "weights.npz").read_bytes()
    assert (a / "meta.json").read_bytes() == (b / "meta.json").read_bytes()


def test_weights_not_matching_their_metadata_are_refused(tmp_path, rom, other_rom):
    first, second = rom, other_rom
    first.save(tmp_path / "m")
    second.save(tmp_path / "other")
    # what a crash between two separate writes used to leave: new weights beside the old metadata
    (tmp_path / "m" / "weights.npz").write_bytes((tmp_path / "other" / "weights.npz").read_bytes())
    with pytest.raises(ValueError, match="inconsistent.*weights.npz does not match"):
        PIROM.load(tmp_path / "m")


def test_saving_over_a_model_replaces_it_whole_and_leaves_no_temporary_folder(tmp_path, rom, other_rom):
    first, second = rom, other_rom
    first.save(tmp_path / "m")
    second.save(tmp_path / "m")
    assert PIROM.load(tmp_path / "m").predict(5.0, 0.02, 5e5) == second.predict(5.0, 0.02, 5e5)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m"]


@pytest.mark.parametrize("missing", ["weights.npz", "meta.json"])
def test_a_model_folder_missing_either_file_names_it(rom, tmp_path, missing):
    (rom.save(tmp_path / "m") / missing).unlink()
    with pytest.raises(FileNotFoundError, match=f"PIROM model file missing: .*m/{missing}.*aerorom-train"):
        PIROM.load(tmp_path / "m")


@pytest.mark.parametrize(
    "edit, problem",
    [
        (lambda meta: meta.pop("physics"), r"meta.json: missing keys \['physics'\]"),
        (lambda meta: meta.update(format_version=99), "meta.json: format_version 99 unsupported"),
        (lambda meta: meta.clear(), "meta.json: missing keys"),
    ],
)
def test_meta_json_without_its_keys_or_version_is_refused_naming_it(rom, tmp_path, edit, problem):
    meta_path = rom.save(tmp_path / "m") / "meta.json"
    meta = json.loads(meta_path.read_text())
    edit(meta)
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=problem):
        PIROM.load(tmp_path / "m")


def test_an_edited_digest_is_refused(rom, tmp_path):
    meta_path = rom.save(tmp_path / "m") / "meta.json"
    meta = json.loads(meta_path.read_text())
    meta["state_sha256"] = "0" * 64
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="inconsistent: weights.npz does not match the digest in meta.json"):
        PIROM.load(tmp_path / "m")


# ---------------------------------------------------------------------------------- training inputs, configs
@pytest.mark.parametrize(
    "overrides, key",
    [
        ({"width": 0}, "model.width"),
        ({"activation": "gelu"}, "model.activation"),
        ({"inputs": ["alpha_deg", "thickness"]}, "model.inputs"),
        ({"lr": -1.0}, "model.lr"),
        ({"name": "a/b"}, "model.name"),
        ({"epochs": 0}, "model.epochs"),
        ({"loss": "l1"}, "model.loss"),
        ({"loss": "huber", "huber_delta": 0.0}, "model.huber_delta"),
    ],
)
def test_bad_model_config_is_named(data, overrides, key):
    from aerorom.config import ConfigError

    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        fit_pirom(*data, {**TINY, **overrides}, seed=0, progress=False)


def test_bad_training_data_is_named(data):
    train, val = data
    bad = train.copy()
    bad.loc[bad.index[3], "cd"] = np.nan
    with pytest.raises(ValueError, match="train data: non-finite value in data row 4"):
        fit_pirom(bad, val, TINY, seed=0, progress=False)
    with pytest.raises(ValueError, match=r"val data: missing columns \['cl'\]"):
        fit_pirom(train, val.drop(columns="cl"), TINY, seed=0, progress=False)


SAVE_FOREVER = """
import sys
from aerorom.rom import PIROM
models = [PIROM.load(p) for p in sys.argv[2:]]
for i in range(10**9):
    models[i % 2].save(sys.argv[1])
    print(i, flush=True)
"""


@pytest.mark.slow
def test_a_save_killed_midway_leaves_the_old_model_or_the_new_one_whole(rom, other_rom, tmp_path):
    """A real process saving two models in turn over one folder, killed (-9) while it saves; three times."""
    a, b = rom.save(tmp_path / "a"), other_rom.save(tmp_path / "b")
    target = tmp_path / "models" / "m"
    query = (np.linspace(-4.0, 12.0, 9), 0.02, 4e5)
    want = [np.concatenate(m.predict(*query)) for m in (rom, other_rom)]
    for _ in range(3):
        proc = subprocess.Popen(
            [sys.executable, "-c", SAVE_FOREVER, str(target), str(a), str(b)],
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
        )
        try:
            wait_until(lambda p=proc: p.stdout.readline().startswith("3"), "the saver saved no four models", poll=0)
        finally:
            stop(proc, signal.SIGKILL)
        got = np.concatenate(PIROM.load(target).predict(*query))  # neither torn nor missing
        assert any(np.array_equal(got, w) for w in want)
    rom.save(target)  # the next save clears what the killed writers left beside the folder
    assert sorted(p.name for p in target.parent.iterdir()) == ["m"]


def test_a_binary_meta_json_names_the_file(rom, tmp_path):
    (rom.save(tmp_path / "m") / "meta.json").write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(ValueError, match=r"malformed .*meta\.json: not a text \(JSON\) file"):
        PIROM.load(tmp_path / "m")
    (tmp_path / "m" / "meta.json").write_text("[1, 2]")
    with pytest.raises(ValueError, match=r"meta\.json: expected a JSON object, got list"):
        PIROM.load(tmp_path / "m")


# ------------------------------------------------------------------------------------ queries outside the envelope
# the audit's case: alpha 89 deg, camber 10 % (CL 8.3, L/D 19,000 were returned silently)
FAR = (89.0, 0.1, 5e5)


@pytest.fixture(params=["pirom", "ensemble"])
def enveloped(request, rom, other_rom):
    """A fresh copy of the session PI-ROM, or a two-seed ensemble of copies (tests change their policy)."""
    model = copy.deepcopy(rom) if request.param == "pirom" else PIROMEnsemble([rom, other_rom], seeds=[0, 1])
    model.outside, model.outside_count = "raise", 0  # the copy carries what other tests' queries counted
    return model


def _inside_point(rom) -> tuple[float, float, float]:
    (a0, a1), (c0, c1), (r0, r1) = (rom.envelope[k] for k in ("alpha_deg", "camber", "re"))
    return 0.5 * (a0 + a1), 0.5 * (c0 + c1), math.sqrt(r0 * r1)


def test_a_query_outside_the_envelope_is_refused_by_default_naming_input_value_and_envelope(enveloped):
    (a0, a1), (c0, c1) = enveloped.envelope["alpha_deg"], enveloped.envelope["camber"]
    with pytest.raises(OutsideEnvelope, match=rf"alpha_deg=89 outside \[{a0:g}, {a1:g}\], camber=0.1 outside"):
        enveloped.predict(*FAR)
    inside = _inside_point(enveloped)
    alphas = np.array([inside[0], 89.0, inside[0], 60.0])
    with pytest.raises(OutsideEnvelope, match=r"2 of 4 queries lie outside.*first: alpha_deg=89 outside"):
        enveloped.predict(alphas, inside[1], inside[2])
    assert isinstance(OutsideEnvelope("x"), ValueError)  # callers catching ValueError keep working
    assert enveloped.outside_count == 0  # nothing was answered
    assert c0 <= inside[1] <= c1


def test_nan_policy_answers_inside_queries_and_marks_the_others(enveloped):
    inside = _inside_point(enveloped)
    alphas = np.array([inside[0], 89.0, inside[0] - 1.0, -60.0])
    cl, cd = enveloped.predict(alphas, inside[1], inside[2], outside="nan")
    assert np.isnan(cl).tolist() == np.isnan(cd).tolist() == [False, True, False, True]
    ref_cl, ref_cd = enveloped.predict(alphas[[0, 2]], inside[1], inside[2])
    np.testing.assert_allclose(cl[[0, 2]], ref_cl, rtol=0, atol=1e-12)
    np.testing.assert_allclose(cd[[0, 2]], ref_cd, rtol=0, atol=1e-12)
    assert all(math.isnan(v) for v in enveloped.predict(*FAR, outside="nan"))
    assert enveloped.outside_count == 3  # the count says how many answers were not the model's own


def test_clip_policy_answers_at_the_nearest_envelope_point_like_coefficients(enveloped):
    (a0, a1), (c0, c1) = enveloped.envelope["alpha_deg"], enveloped.envelope["camber"]
    clipped = enveloped.predict(a1, c1, FAR[2])
    assert enveloped.predict(*FAR, outside="clip") == pytest.approx(clipped, abs=1e-12)
    assert enveloped.coefficients(*FAR) == pytest.approx(clipped, abs=1e-12)
    arrays = enveloped.predict(np.array([89.0, -89.0]), np.array([0.1, -0.1]), FAR[2], outside="clip")
    low = enveloped.predict(a0, c0, FAR[2])
    np.testing.assert_allclose(arrays[0], [clipped[0], low[0]], rtol=0, atol=1e-12)
    np.testing.assert_allclose(arrays[1], [clipped[1], low[1]], rtol=0, atol=1e-12)
    assert enveloped.outside_count == 4


def test_extrapolate_policy_gives_the_network_answer_on_every_path(enveloped):
    alphas = np.linspace(-30.0, 30.0, 25)  # the batch path (> 6 queries) and the scalar one must agree
    cl, cd = enveloped.predict(alphas, 0.03, 2e6, outside="extrapolate")
    assert np.isfinite(cl).all() and np.isfinite(cd).all()
    for i in (0, 12, 24):
        assert enveloped.predict(float(alphas[i]), 0.03, 2e6, outside="extrapolate") == pytest.approx(
            (cl[i], cd[i]), abs=1e-12
        )
    assert enveloped.outside_count == int(np.count_nonzero(~enveloped.in_envelope(alphas, 0.03, 2e6))) + 3


def test_the_default_policy_is_a_setting_of_the_model_and_a_bad_one_is_named(enveloped):
    enveloped.outside = "nan"
    assert all(math.isnan(v) for v in enveloped.predict(*FAR))
    with pytest.raises(
        ValueError, match=r"outside='ignore' is not a policy.*\['raise', 'clip', 'nan', 'extrapolate'\]"
    ):
        enveloped.predict(*FAR, outside="ignore")
    with pytest.raises(ValueError, match="outside='clamp' is not a policy"):
        enveloped.predict(*_inside_point(enveloped), outside="clamp")  # refused where it would not matter too
    with pytest.raises(ValueError, match="outside='clamp' is not a policy"):
        enveloped.predict(np.full(8, _inside_point(enveloped)[0]), 0.02, _inside_point(enveloped)[2], outside="clamp")
    with pytest.raises(ValueError, match="outside='warn' is not a policy"):
        enveloped.outside = "warn"
    assert enveloped.outside == "nan" and set(OUTSIDE_POLICIES) == {"raise", "clip", "nan", "extrapolate"}


@pytest.mark.parametrize("policy", OUTSIDE_POLICIES)
def test_invalid_queries_are_errors_under_every_policy(enveloped, policy):
    # NaN, inf and camber in percent are not operating points at all: no policy turns them into an answer
    for args, name in (
        ((math.nan, 0.02, 5e5), "alpha_deg"),
        ((5.0, 2.0, 5e5), "camber"),
        ((5.0, 0.02, math.inf), "re"),
    ):
        with pytest.raises(ValueError, match=f"{name}=.* is not a valid query"):
            enveloped.predict(*args, outside=policy)
        with pytest.raises(ValueError, match=f"{name}=.* is not a valid query"):
            enveloped.predict(*(np.full(8, v) for v in args), outside=policy)


def test_the_policy_survives_save_and_load_as_the_safe_default(rom, tmp_path):
    model = copy.deepcopy(rom)
    model.outside = "extrapolate"
    model.save(tmp_path / "m")
    loaded = PIROM.load(tmp_path / "m")
    assert loaded.outside == "raise"  # a setting of the session, not of the file: a loaded model starts safe
    with pytest.raises(OutsideEnvelope):
        loaded.predict(*FAR)


def test_an_envelope_beyond_the_plausible_range_still_refuses_implausible_float_queries(enveloped):
    """The float fast path checks the envelope and plausibility with one box, their intersection: a query inside
    a (too wide) envelope but implausible is an error naming the input, as it is on the array path."""
    enveloped._set_envelope({**enveloped.envelope, "camber": (-0.5, 0.5)})  # wider than VALID_RANGE's +-0.2
    for policy in OUTSIDE_POLICIES:
        with pytest.raises(ValueError, match=r"camber=0.3 is not a valid query.*fraction of chord"):
            enveloped.predict(5.0, 0.3, 5e5, outside=policy)
        with pytest.raises(ValueError, match=r"camber=0.3 is not a valid query"):
            enveloped.predict(np.full(3, 5.0), 0.3, 5e5, outside=policy)
    a, _, r = _inside_point(enveloped)
    cl, cd = enveloped.predict(a, 0.1, r)
    want = enveloped.predict(np.full(2, a), np.full(2, 0.1), np.full(2, r))
    assert (cl, cd) == pytest.approx((want[0][0], want[1][0]), rel=0, abs=1e-12)
    assert enveloped.outside_count == 0


@pytest.mark.parametrize("kind", ["pirom", "ensemble"])
def test_a_loaded_model_starts_with_a_fresh_count_and_the_safe_policy(rom, other_rom, tmp_path, kind):
    """The count of outside answers and the policy of a loaded model are those of a fresh one, and its predictions
    are the saved model's."""
    model = copy.deepcopy(rom) if kind == "pirom" else PIROMEnsemble([rom, other_rom], seeds=[0, 1])
    model.save(tmp_path / "m")
    loaded = (PIROM if kind == "pirom" else PIROMEnsemble).load(tmp_path / "m")
    assert loaded.outside_count == 0 and loaded.outside == "raise"
    q = _inside_point(loaded)
    assert loaded.predict(*q) == pytest.approx(model.predict(*q), rel=0, abs=1e-12)
    assert loaded.outside_count == 0


# ------------------------------------------------------------------------------------- issue 25: query types
NOT_REAL = [
    np.array([5 + 1j]),
    5 + 1j,
    True,
    np.bool_(False),
    "5",
    b"5",
    "5e5",
    None,
    np.array(["5"]),
    [1.0, "2"],
    np.array([True, False]),
    {"alpha": 5.0},
]


@pytest.mark.parametrize("bad", NOT_REAL, ids=repr)
@pytest.mark.parametrize("position, name", [(0, "alpha_deg"), (1, "camber"), (2, "re")])
def test_a_query_that_is_not_real_numbers_is_a_type_error_naming_the_argument(enveloped, bad, position, name):
    args = [5.0, 0.02, 5e5]
    args[position] = bad
    for call in (enveloped.predict, enveloped.coefficients, enveloped.in_envelope):
        with pytest.raises(TypeError, match=f"^{name} must be a real number or an array of real numbers") as err:
            call(*args)
        assert "\n" not in str(err.value)
    arrays = [np.full(8, v) for v in (5.0, 0.02, 5e5)]  # the batch path checks the same way
    arrays[position] = bad
    with pytest.raises(TypeError, match=f"^{name} must be a real number"):
        enveloped.predict(*arrays)
    assert enveloped.outside_count == 0


def test_real_numbers_of_any_numeric_type_are_queries(enveloped):
    a, c, r = _inside_point(enveloped)
    want = enveloped.predict(float(a), float(c), float(r))
    for args in ((np.float32(a), c, r), (a, np.float64(c), int(r)), ([a, a], [c, c], [r, r]), (np.array(a), c, r)):
        cl, cd = enveloped.predict(*args)
        assert np.allclose(cl, want[0], rtol=0, atol=1e-6) and np.allclose(cd, want[1], rtol=0, atol=1e-7)
    assert enveloped.predict(int(round(a)), c, r) == pytest.approx(enveloped.predict(float(round(a)), c, r), abs=0)


# ------------------------------------------------------------------------------- issue 25: concurrent save/load
SAVE_TURNS = """
import sys
from aerorom.rom import PIROM
models = [PIROM.load(p) for p in sys.argv[3:]]
for i in range(int(sys.argv[2])):
    models[i % 2].save(sys.argv[1])
"""


@pytest.mark.slow
def test_loads_while_two_processes_save_the_folder_get_one_whole_model(rom, other_rom, tmp_path):
    """Two real writer processes save two models in turn over one folder while this process loads it: every load
    is one of the two models, whole (the reader read meta.json, then the weights twice, by path: 2 of 4,553 loads
    mixed two saves). Bounded: the writers stop after their saves, the reader after 40 s at most."""
    a, b = rom.save(tmp_path / "a"), other_rom.save(tmp_path / "b")
    target = tmp_path / "m"
    rom.save(target)
    query = (np.linspace(-4.0, 12.0, 9), 0.02, 4e5)
    want = [np.concatenate(m.predict(*query)) for m in (rom, other_rom)]
    writers = [
        subprocess.Popen([sys.executable, "-c", SAVE_TURNS, str(target), "1500", str(a), str(b)]) for _ in range(2)
    ]
    loads, deadline = 0, time.monotonic() + 40.0
    try:
        while any(w.poll() is None for w in writers) and time.monotonic() < deadline:
            got = np.concatenate(PIROM.load(target).predict(*query))
            assert any(np.array_equal(got, w) for w in want)
            loads += 1
    finally:
        for w in writers:
            stop(w, signal.SIGKILL)
    assert loads >= 50, f"only {loads} loads overlapped the saves"


def test_a_save_landing_after_the_reader_parsed_meta_json_does_not_mix_two_models(
    rom, other_rom, tmp_path, monkeypatch
):
    """The race of the test above made certain: another model is saved over the folder (a real save) the moment
    the reader has parsed meta.json. The load is then still one whole model (it read the weights from the same
    version of the folder), not a refusal or a mix."""
    target = rom.save(tmp_path / "m")
    parse, saved = json.loads, []

    def parse_then_save(text, *args, **kwargs):
        obj = parse(text, *args, **kwargs)
        if not saved and isinstance(obj, dict) and "state_sha256" in obj:
            saved.append(other_rom.save(target))
        return obj

    monkeypatch.setattr(json, "loads", parse_then_save)
    loaded = PIROM.load(target)
    monkeypatch.undo()
    assert saved  # the save did land in the middle of the load
    query = (np.linspace(-4.0, 12.0, 9), 0.02, 4e5)
    assert np.array_equal(np.concatenate(loaded.predict(*query)), np.concatenate(rom.predict(*query)))
    assert np.array_equal(np.concatenate(PIROM.load(target).predict(*query)), np.concatenate(other_rom.predict(*query)))


@pytest.mark.slow
def test_an_ensemble_load_during_saves_gets_one_whole_ensemble(rom, other_rom, tmp_path):
    ensembles = [PIROMEnsemble([rom, other_rom], seeds=[0, 1]), PIROMEnsemble([other_rom, rom], seeds=[1, 0])]
    sources = [e.save(tmp_path / f"e{i}") for i, e in enumerate(ensembles)]
    target = tmp_path / "e"
    ensembles[0].save(target)
    script = SAVE_TURNS.replace("PIROM.load", "PIROMEnsemble.load").replace(
        "from aerorom.rom import PIROM", "from aerorom.rom.ensemble import PIROMEnsemble"
    )
    writer = subprocess.Popen([sys.executable, "-c", script, str(target), "400", *map(str, sources)])
    query = (np.linspace(-4.0, 12.0, 9), 0.02, 4e5)
    want = np.concatenate(ensembles[0].predict(*query))  # the mean of the same two members either way round
    loads, deadline = 0, time.monotonic() + 40.0
    try:
        while writer.poll() is None and time.monotonic() < deadline:
            loaded = PIROMEnsemble.load(target)
            assert loaded.seeds in ([0, 1], [1, 0])
            np.testing.assert_allclose(np.concatenate(loaded.predict(*query)), want, rtol=0, atol=1e-14)
            loads += 1
    finally:
        stop(writer, signal.SIGKILL)
    assert loads >= 20, f"only {loads} loads overlapped the saves"


# ------------------------------------------------------------------------------------ issue 25: bad metadata
def _set(path: str, value):
    def edit(meta):
        *parents, key = path.split(".")
        node = meta
        for parent in parents:
            node = node[parent]
        node[key] = value

    return edit


@pytest.mark.parametrize(
    "edit, problem",
    [
        (_set("scalers", "oops"), r"scalers must be a mapping .*got str"),
        (_set("config", "oops"), r"config must be a mapping, got str"),
        (_set("envelope", "oops"), r"envelope must be a mapping"),
        (_set("envelope.re", "wide"), r"envelope re must be a finite \(min, max\) pair"),
        (_set("metrics", [1, 2]), r"metrics must be a mapping, got list"),
        (_set("config.width", 16), r"config\.width 16 contradicts the weights: lift\.0\.weight has shape \(8, 3\)"),
        (_set("config.depth", 3), r"config\.depth 3 / config\.linear_layers 0 contradict the weights"),
        (_set("config.inputs", ["alpha_deg", "log_re"]), r"scalers\.feature_mean must be a list of 3 numbers"),
        (_set("config.re_coupling", "linear"), r"config\.(inputs|re_coupling).* contradicts the weights"),
        (_set("config.activation", "gelu"), r"model\.activation 'gelu' unknown"),
        (_set("scalers.feature_std", [1.0, 0.0, 1.0, 1.0]), r"scalers\.feature_std must be positive"),
        (_set("scalers.target_mean", [0.0]), r"scalers\.target_mean must be a list of 2 numbers"),
        (_set("scalers.feature_names", ["a", "b", "c", "d"]), r"scalers\.feature_names .* do not match"),
        (_set("physics.lift", "oops"), r"malformed physics parameters"),
    ],
)
def test_metadata_contradicting_the_weights_names_the_file_and_key(rom, tmp_path, edit, problem):
    meta_path = rom.save(tmp_path / "m") / "meta.json"
    meta = json.loads(meta_path.read_text())
    edit(meta)
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=rf"^{tmp_path}/m/meta\.json: .*{problem}") as err:
        PIROM.load(tmp_path / "m")
    assert "\n" not in str(err.value)
