"""Robustness of the ROM layer: model files (torn, tampered, missing, corrupt, killed mid-save, byte-stable) and
queries (NaN, inf, wrong shapes, camber in percent, non-numeric), on a small real PI-ROM (tests/rom/conftest.py).

Issue 12 case -> test (module), for model files and queries:

- PIROM.save wrote pirom.pt and meta.json as two writes: new weights beside old metadata loaded silently
    -> test_weights_not_matching_their_metadata_are_refused (the torn folder),
       test_saving_over_a_model_replaces_it_whole_and_leaves_no_temporary_folder (here)
- pirom.pt never byte-identical between runs (DVC sees a change)
    -> test_saved_model_folder_is_byte_identical_when_the_weights_are (here); across processes:
       test_saved_model_reproduces_golden_values (tests/rom/test_golden.py)
- Missing or corrupt meta.json / pirom.pt -> test_load_errors_name_the_file,
    test_a_model_folder_missing_either_file_names_it, test_meta_json_without_its_keys_or_version_is_refused_naming_it,
    test_an_edited_digest_is_refused (here); ensembles: test_ensemble_save_load_round_trip (tests/rom/test_wing.py);
    a folder the simulator cannot use: test_rom_aero_loads_a_pirom_folder_and_refuses_an_empty_one
    (tests/simulation/test_aero.py)
- Queries: NaN, inf, camber in percent, negative Re, non-numeric -> test_bad_queries_raise_naming_the_argument,
    test_other_non_numeric_queries_name_the_argument (here)
- Queries: wrong shapes -> test_shape_mismatch_and_envelope_nan (here)
- Bad training inputs and configs -> test_bad_model_config_is_named, test_bad_training_data_is_named (here);
    baseline fits: test_nan_in_fit_data_is_named, test_unidentifiable_data_is_rejected (tests/rom/test_baseline.py)
- Queries outside the envelope (PIROM.predict's policy: raise / clip / NaN, with the count reported): being written
    with that policy; its tests go with it. Today's flag: test_in_envelope_uses_training_ranges
    (tests/rom/test_pirom.py), test_envelope_inside_and_outside (tests/rom/test_wing.py).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from aerorom.rom import PIROM
from aerorom.rom.train import fit_pirom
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
        (("five", 0.02, 5e5), "alpha_deg"),
    ],
)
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
        ((None, 0.02, 5e5), "alpha_deg"),
        ((1 + 2j, 0.02, 5e5), "alpha_deg must be numeric"),
        ((np.array(["a"]), 0.0, 5e5), "alpha_deg must be numeric"),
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
    (tmp_path / "m" / "pirom.pt").write_bytes(b"not a torch file")
    with pytest.raises(ValueError, match="pirom.pt"):
        PIROM.load(tmp_path / "m")


def test_saved_model_folder_is_byte_identical_when_the_weights_are(tmp_path, rom):
    a = rom.save(tmp_path / "a")
    b = PIROM.load(a).save(tmp_path / "b")  # the same weights, from another object, into another folder
    assert (a / "pirom.pt").read_bytes() == (b / "pirom.pt").read_bytes()
    assert (a / "meta.json").read_bytes() == (b / "meta.json").read_bytes()


def test_weights_not_matching_their_metadata_are_refused(tmp_path, rom, other_rom):
    first, second = rom, other_rom
    first.save(tmp_path / "m")
    second.save(tmp_path / "other")
    # what a crash between two separate writes used to leave: new weights beside the old metadata
    (tmp_path / "m" / "pirom.pt").write_bytes((tmp_path / "other" / "pirom.pt").read_bytes())
    with pytest.raises(ValueError, match="inconsistent.*pirom.pt does not match"):
        PIROM.load(tmp_path / "m")


def test_saving_over_a_model_replaces_it_whole_and_leaves_no_temporary_folder(tmp_path, rom, other_rom):
    first, second = rom, other_rom
    first.save(tmp_path / "m")
    second.save(tmp_path / "m")
    assert PIROM.load(tmp_path / "m").predict(5.0, 0.02, 5e5) == second.predict(5.0, 0.02, 5e5)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m"]


@pytest.mark.parametrize("missing", ["pirom.pt", "meta.json"])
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
    with pytest.raises(ValueError, match="inconsistent: pirom.pt does not match the digest in meta.json"):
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
