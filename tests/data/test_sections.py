"""Fractional-camber sections (the wing dataset): labels, XFOIL-identical coordinates against the real XFOIL,
the camber-OR-Re split rule, the capped outlier rule and the spec's checks."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from omegaconf import OmegaConf

from aerorom.config import ConfigError, to_schema
from aerorom.data import xfoil
from aerorom.data.cleaning import flag_outliers
from aerorom.data.naca import coordinates_for, naca4_coordinates, naca4_params, section_label
from aerorom.data.polars import parse_polar
from aerorom.data.spec import DatasetConfig, airfoils, jobs
from aerorom.data.splits import assign_splits

REPO = Path(__file__).resolve().parents[2]
WING = REPO / "conf" / "dataset" / "wing.yaml"


def wing_spec(**kw) -> DatasetConfig:
    node = OmegaConf.merge(OmegaConf.load(WING), kw)
    return to_schema(node, DatasetConfig, "dataset")


# ---------------------------------------------------------------------------------------------------------------
# labels and coordinates


@pytest.mark.parametrize(
    "camber, label",
    [(0.015, "NACA1.5412"), (0.005, "NACA0.5412"), (0.0525, "NACA5.25412"), (0.02, "NACA2412"), (0.0, "NACA0012")],
)
def test_fractional_labels_round_trip(camber, label):
    assert section_label(camber, 0.4, 0.12) == label
    m, p, t = naca4_params(label)
    assert m == pytest.approx(camber, abs=1e-12) and t == 0.12 and p == (0.4 if camber else 0.0)
    assert section_label(m, 0.4, 0.12) == label
    assert (xfoil.coordinate_file(label) is None) == (camber * 100 == int(camber * 100))  # a plain code: NACA


def test_every_wing_camber_round_trips_and_integer_ones_keep_their_code():
    spec = wing_spec()
    labels = airfoils(spec)
    assert len(labels) == 13 and len(set(labels)) == 13
    assert [naca4_params(x)[0] for x in labels] == pytest.approx(spec.section.camber)
    assert {"NACA0012", "NACA1412", "NACA2412", "NACA6412"} <= set(labels) and "NACA1.5412" in labels
    assert xfoil.polar_filename("NACA1.5412", 304000.0) == "NACA1.5412_Re304000_N9.pol"


def test_coordinates_follow_xfoils_naca4_construction():
    xy = naca4_coordinates(0.02, 0.4, 0.12)
    assert xy.shape == (245, 2)
    assert xy[0, 0] == xy[-1, 0] == 1.0 and xy[122].tolist() == [0.0, 0.0]  # TE -> upper -> LE -> lower -> TE
    assert xy[0, 1] - xy[-1, 1] == pytest.approx(0.00252, abs=1e-6)  # open trailing edge (-0.1015)
    assert (xy[:122, 1] > xy[:0:-1][:122, 1]).all()  # upper above lower at the same x (thickness added vertically)
    np.testing.assert_array_equal(xy[:, 0], naca4_coordinates(0.0, 0.0, 0.12)[:, 0])
    assert xfoil.coordinate_file("NACA2412") is None and xfoil.coordinate_file("NACA1.5412").startswith("NACA1.5412\n")


def test_coordinate_airfoils_enter_the_input_digest_and_plain_codes_keep_theirs(monkeypatch):
    spec = wing_spec()
    job = next(j for j in jobs(spec, "/tmp") if j.airfoil == "NACA1.5412")
    before = xfoil.input_digest(job)
    assert "LOAD foil.dat" in xfoil.setup_commands(job.airfoil, job.re) and before != xfoil.input_digest(
        dataclasses.replace(job, airfoil="NACA2412")
    )
    text = xfoil.coordinate_file(job.airfoil)
    monkeypatch.setattr(xfoil, "coordinate_file", lambda airfoil, load=None: text.replace("0.", "0.0", 1))
    assert xfoil.input_digest(job) != before
    monkeypatch.undo()
    # the paper dataset's XFOIL input is unchanged: its committed manifest still matches every job
    paper = to_schema(OmegaConf.load(REPO / "conf" / "dataset" / "paper.yaml"), DatasetConfig, "dataset")
    raw = REPO / "data" / "raw" / "paper"
    manifest = json.loads((raw / "manifest.json").read_text())
    assert {j.out_path.name: xfoil.input_digest(j) for j in jobs(paper, raw)} == {
        name: entry["input"] for name, entry in manifest.items()
    }


@pytest.mark.xfoil
def test_loaded_coordinates_give_xfoils_builtin_naca2412_polar(tmp_path):
    alphas = [-4, -2, 0, 2, 4, 8]
    builtin = parse_polar(xfoil.run_polar("NACA2412", 1e6, alphas, out_path=tmp_path / "builtin.pol", timeout_s=60))
    loaded = parse_polar(
        xfoil.run_polar("NACA2412", 1e6, alphas, out_path=tmp_path / "loaded.pol", timeout_s=60, load=True)
    )
    assert len(builtin) == len(alphas)
    pd.testing.assert_frame_equal(builtin, loaded)  # every digit XFOIL prints: CL, CD, CDp, CM, transition


@pytest.mark.xfoil
def test_fractional_section_runs_and_sits_between_its_neighbours(tmp_path):
    cl0 = {}
    for label in ("NACA1412", "NACA1.5412", "NACA2412"):
        polar = parse_polar(xfoil.run_polar(label, 1e6, [0, 2], out_path=tmp_path / f"{label}.pol", timeout_s=60))
        cl0[label] = polar.set_index("alpha").loc[0, "CL"]
    assert polar.attrs["airfoil"] == "NACA 2412"
    assert parse_polar(tmp_path / "NACA1.5412.pol").attrs["airfoil"] == "NACA1.5412"
    assert cl0["NACA1412"] < cl0["NACA1.5412"] < cl0["NACA2412"]
    assert coordinates_for("NACA1.5412")[60, 1] == pytest.approx(
        (coordinates_for("NACA1412")[60, 1] + coordinates_for("NACA2412")[60, 1]) / 2
    )


# ---------------------------------------------------------------------------------------------------------------
# splits


def wing_table(spec: DatasetConfig) -> pd.DataFrame:
    rows = [(a, naca4_params(a)[0], r, x) for a in airfoils(spec) for r in spec.re for x in (0.0, 1.0)]
    return pd.DataFrame(rows, columns=["airfoil", "camber", "re", "alpha_deg"])


def test_split_never_puts_a_held_out_camber_or_re_into_train_or_val():
    spec = wing_spec()
    table = wing_table(spec)
    split = assign_splits(table, spec, seed=0)

    def near(col, values):
        return np.isclose(table[col].to_numpy()[:, None], np.asarray(values)[None, :]).any(axis=1)

    test = near("camber", spec.test_camber) | near("re", spec.test_re)
    val_key = near("camber", spec.val_camber) | near("re", spec.val_re)
    assert (split[test] == "test").all() and (split[~test] != "test").all()
    assert (split[~test & val_key] == "val").all() and (split[~test & ~val_key] == "train").all()
    polars = table.assign(split=split).groupby(["airfoil", "re"])["split"].first().value_counts().to_dict()
    assert polars == {"test": 46, "val": 38, "train": 72}
    assert split.tolist() == assign_splits(table, spec, seed=7).tolist()  # no randomness in the rule


def test_committed_wing_splits_follow_the_config():
    spec = wing_spec()
    table = pd.read_csv(REPO / "data" / "processed" / "wing" / "all.csv")
    assert (assign_splits(table, spec, seed=0) == table["split"]).all()
    train_val = table[table["split"] != "test"]
    assert not np.isclose(train_val["camber"].to_numpy()[:, None], spec.test_camber).any()
    assert not train_val["re"].isin(spec.test_re).any()
    train = table[table["split"] == "train"]
    assert not np.isclose(train["camber"].to_numpy()[:, None], spec.val_camber + spec.test_camber).any()
    assert not train["re"].isin(spec.val_re + spec.test_re).any()


# ---------------------------------------------------------------------------------------------------------------
# outliers


def stalled_polar(jump_at: float | None = None) -> pd.DataFrame:
    """Attached to 11 deg, then an irregular post-stall branch (as XFOIL gives at low Re) up to 20 deg."""
    a = np.arange(-8, 20.5, 0.5)
    attached = 0.11 * (a + 2)
    cl = np.where(a < 11, attached, 0.11 * 13 - 0.06 * (a - 11) + 0.12 * np.sin(2.1 * a))
    cd = np.where(a < 11, 0.006 + 0.008 * attached**2, 0.02 * np.exp(0.15 * (a - 11)) * (1 + 0.3 * np.sin(1.7 * a)))
    if jump_at is not None:
        cl = cl + np.where(a == jump_at, 0.2, 0.0)
    n = len(a)
    return pd.DataFrame(
        {"alpha_deg": a, "cl": cl, "cd": cd, "cdp": cd / 3, "cm": np.full(n, -0.05), "xtr_top": 0.5, "xtr_bot": 0.9}
    )


def test_outlier_rule_does_not_cascade_into_stall():
    spec = wing_spec()
    uncapped = dataclasses.replace(spec, outlier_max_flags=10**6)  # the rule before the cap
    assert flag_outliers(stalled_polar(), uncapped).sum() > 15  # what the cap prevents
    assert flag_outliers(stalled_polar(), spec).sum() <= 2 * spec.outlier_max_flags


def test_an_isolated_jump_is_still_flagged_beside_a_stall():
    spec = wing_spec()
    frame = stalled_polar(jump_at=3.0)
    mask = flag_outliers(frame, spec)
    assert mask[frame["alpha_deg"] == 3.0].all()
    assert not mask[(frame["alpha_deg"] < 10) & (frame["alpha_deg"] != 3.0)].any()  # attached neighbours kept


# ---------------------------------------------------------------------------------------------------------------
# spec checks


@pytest.mark.parametrize(
    "override, key",
    [
        ({"test_camber": [0.017]}, "dataset.test_camber"),
        ({"val_camber": [0.015]}, "dataset.val_camber.*also in dataset.test_camber"),
        ({"val_camber": [0.005, 0.005]}, "dataset.val_camber has repeated"),
        ({"section": {"camber_pos": 0.45}}, "section.camber_pos"),
        ({"section": {"thickness": 0.0}}, "section.thickness"),
        ({"section": {"camber": [0.12]}}, "section.camber"),
        ({"section": {"camber": [0.01, 0.01]}}, "section.camber has repeated"),
        ({"section": {"camber": []}}, "section.camber"),
        ({"outlier_max_flags": -1}, "outlier_max_flags"),
    ],
)
def test_bad_wing_spec_values_name_the_key(override, key):
    with pytest.raises(ConfigError, match=key):
        wing_spec(**override)


def test_held_out_cambers_need_a_section():
    base = {"name": "t", "airfoils": ["NACA2412"], "re": [3e5, 1e6], "test_re": [1e6], "test_camber": [0.02]}
    with pytest.raises(ConfigError, match="test_camber.*need a 'section'"):
        to_schema(base, DatasetConfig, "dataset")
