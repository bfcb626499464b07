"""The `section` dataset: one coordinate section (the S1223) at its flap angles. Its config's values and checks (a bad
key is named), its jobs (flap x Re, flapped file names) and cost, the split (whole flap angles and whole Re held out,
each between training neighbours), the NACA datasets' jobs and digests unchanged, and a small real-XFOIL generation
and prepare through the two data apps (the flap column, the splits, the separated band's counts, the figures)."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from omegaconf import OmegaConf

from aerorom.apps import data as data_app
from aerorom.apps import prepare as prepare_app
from aerorom.config import ConfigError, to_schema
from aerorom.data import xfoil
from aerorom.data.coordinates import section_shape
from aerorom.data.prepare import BAND_COLUMNS, prepare
from aerorom.data.spec import COORDINATE_SECONDS_PER_POINT, DatasetConfig, alphas, estimate_cost, jobs
from aerorom.data.splits import assign_splits
from aerorom.data.tables import COLUMNS, FLAP_COLUMN, FLAPPED_COLUMNS

REPO = Path(__file__).resolve().parents[2]


def dataset_yaml(name: str) -> dict:
    return OmegaConf.to_container(OmegaConf.load(REPO / "conf" / "dataset" / f"{name}.yaml"))  # type: ignore[return-value]


def spec_of(node: dict) -> DatasetConfig:
    return to_schema(node, DatasetConfig, "dataset")


def section_spec(**changes) -> DatasetConfig:
    node = dataset_yaml("section")
    node.update(changes)
    return spec_of(node)


# ---------------------------------------------------------------------------------------------------------------
# the config


def test_section_config_spans_the_issues_grid():
    spec = section_spec()
    section = spec.coordinate_section
    assert section is not None and section.label() == "s1223" and section.hinge_x == 0.75
    assert min(section.flap_deg) == -10 and max(section.flap_deg) == 25 and len(section.flap_deg) >= 8
    assert (alphas(spec)[0], alphas(spec)[-1], spec.alpha_step, spec.ncrit) == (-8.0, 20.0, 0.5, 9.0)
    res = np.array(sorted(spec.re))
    assert len(res) >= 8 and res[0] == 1.5e5 and res[-1] == 2e6
    # log-spaced: every ratio the same up to the 3-significant-digit rounding XFOIL's header imposes
    ratios = res[1:] / res[:-1]
    assert np.ptp(ratios) < 0.01 * ratios.mean()
    assert all(float(f"{r:.3g}") == r for r in res)


@pytest.mark.parametrize("kind", ["flap", "re"])
def test_every_held_out_flap_and_re_lies_between_two_training_neighbours(kind):
    spec = section_spec()
    assert spec.coordinate_section is not None
    grid = sorted(spec.coordinate_section.flap_deg if kind == "flap" else spec.re)
    test, val = (spec.test_flap, spec.val_flap) if kind == "flap" else (spec.test_re, spec.val_re)
    assert test and val and not set(test) & set(val)
    for value in [*test, *val]:
        i = grid.index(value)
        # its neighbours on the grid, one step either side, are both training values (interpolation only)
        assert 0 < i < len(grid) - 1
        assert grid[i - 1] not in [*test, *val] and grid[i + 1] not in [*test, *val]


BAD = [
    ({"coordinate_section": {"airfoil": "s1223x", "flap_deg": [0.0]}}, "dataset.coordinate_section.airfoil"),
    ({"coordinate_section": {"airfoil": "s1223", "hinge_x": 1.0, "flap_deg": [0.0]}}, "coordinate_section.hinge_x"),
    ({"coordinate_section": {"airfoil": "s1223", "flap_deg": []}}, "dataset.coordinate_section.flap_deg must list"),
    ({"coordinate_section": {"flap_deg": [0.0, 5.0, 0.0]}}, "dataset.coordinate_section.flap_deg has repeated"),
    ({"coordinate_section": {"flap_deg": [0.0, 50.0]}}, r"dataset.coordinate_section.flap_deg \[50.0\] outside"),
    ({"coordinate_section": {"flap_deg": [0.0], "separated_below_deg": -40.0}}, "separated_below_deg"),
    ({"test_flap": [7.0]}, r"dataset.test_flap \[7.0\] not in dataset.coordinate_section.flap_deg"),
    ({"val_flap": [12.5]}, r"dataset.val_flap \[12.5\] is also in dataset.test_flap"),
    ({"val_flap": [2.5, 2.5]}, "dataset.val_flap has repeated values"),
    (
        {"coordinate_section": {"flap_deg": [0.0, 10.0]}, "test_flap": [0.0], "val_flap": [10.0]},
        "leaves no training flap angle",
    ),
    ({"airfoils": ["NACA2412"]}, "dataset.coordinate_section cannot be combined with dataset.airfoils"),
]


@pytest.mark.parametrize(("changes", "message"), BAD, ids=[m.split()[0].strip("\\") for _, m in BAD])
def test_a_bad_section_config_is_refused_naming_its_key(changes, message):
    node = dataset_yaml("section")
    node.update(changes)
    if "coordinate_section" in changes and "test_flap" not in changes:
        node.update(test_flap=[], val_flap=[])  # only the key under test is bad
    with pytest.raises(ConfigError, match=message) as err:
        spec_of(node)
    assert "\n" not in str(err.value)


def test_flap_hold_outs_need_a_coordinate_section():
    node = dataset_yaml("wing")
    node["test_flap"] = [5.0]
    with pytest.raises(ConfigError, match=r"dataset.test_flap/val_flap \[5.0\] need a 'coordinate_section'"):
        spec_of(node)


# ---------------------------------------------------------------------------------------------------------------
# jobs and cost


def test_jobs_are_every_flap_angle_at_every_re_with_flapped_file_names():
    spec = section_spec()
    assert spec.coordinate_section is not None
    todo = jobs(spec, "raw")
    flaps, res = spec.coordinate_section.flap_deg, spec.re
    assert [(j.flap_deg, j.re) for j in todo] == [(d, r) for d in flaps for r in res]
    assert all(j.airfoil == "s1223" and j.hinge_x == 0.75 and j.alphas == tuple(alphas(spec)) for j in todo)
    names = {j.out_path.name for j in todo}
    assert len(names) == len(todo)
    assert {"s1223_F-2.5_Re304000_N9.pol", "s1223_F0_Re150000_N9.pol", "s1223_F25_Re2000000_N9.pol"} <= names
    assert all(j.out_path.parent == Path("raw") for j in todo)
    # one XFOIL input per polar: the flap angle is part of it
    assert len({xfoil.input_digest(j) for j in todo}) == len(todo)


def test_cost_counts_flap_polars_at_the_coordinate_sections_cost_per_point():
    spec = section_spec()
    assert spec.coordinate_section is not None
    cost = estimate_cost(spec, workers=2)
    n_polars = len(spec.coordinate_section.flap_deg) * len(spec.re)
    assert cost["polars"] == n_polars == len(jobs(spec, "raw"))
    assert cost["points"] == n_polars * len(alphas(spec))
    assert cost["cpu_s"] == pytest.approx(cost["points"] * COORDINATE_SECONDS_PER_POINT)
    assert cost["wall_s"] == pytest.approx(cost["cpu_s"] / 2)
    assert COORDINATE_SECONDS_PER_POINT > 2 * xfoil.TYPICAL_SECONDS_PER_POINT  # the S1223 into stall: ~3x a NACA


# computed with the code before coordinate sections and flaps existed (7987419): every job's file name and XFOIL input
# digest, one line each, hashed; and the estimate on 2 workers
NACA_JOBS = {
    "paper": ("008cd2ba1bb7cc128aea7ebe34372390792d26d93b7277e6f4a4a30d0ebd7a4b", 16, 656, 27.552),
    "wing": ("cba2a04c3a64d7e9eafd94cca2fc3757b8882727036332ad91f83736560bd057", 156, 8892, 373.464),
}


@pytest.mark.parametrize("name", sorted(NACA_JOBS))
def test_the_naca_datasets_keep_their_jobs_digests_and_cost(name):
    spec = spec_of(dataset_yaml(name))
    todo = jobs(spec, REPO / "data" / "raw" / name)
    listing = "".join(f"{j.out_path.name} {xfoil.input_digest(j)}\n" for j in todo)
    digest, n_polars, n_points, cpu_s = NACA_JOBS[name]
    assert hashlib.sha256(listing.encode()).hexdigest() == digest
    assert all(j.flap_deg is None for j in todo) and not spec.has_flaps
    cost = estimate_cost(spec, workers=2)
    assert (cost["polars"], cost["points"]) == (n_polars, n_points) and cost["cpu_s"] == pytest.approx(cpu_s)


# ---------------------------------------------------------------------------------------------------------------
# the split


def synthetic_table(spec: DatasetConfig) -> pd.DataFrame:
    """Three angles per (flap, Re) polar of ``spec``: what assign_splits reads (no XFOIL)."""
    assert spec.coordinate_section is not None
    rows = [
        {"airfoil": "s1223", "camber": 0.087, FLAP_COLUMN: d, "re": r, "alpha_deg": a}
        for d in spec.coordinate_section.flap_deg
        for r in spec.re
        for a in (-4.0, 0.0, 6.0)
    ]
    return pd.DataFrame(rows)


def test_the_split_holds_out_whole_flap_angles_or_whole_re_test_first():
    spec = section_spec()
    table = synthetic_table(spec)
    table["split"] = assign_splits(table, spec, seed=0)
    assert table.groupby([FLAP_COLUMN, "re"])["split"].nunique().max() == 1  # whole polars
    test = table[FLAP_COLUMN].isin(spec.test_flap) | table["re"].isin(spec.test_re)
    val = ~test & (table[FLAP_COLUMN].isin(spec.val_flap) | table["re"].isin(spec.val_re))
    assert (table["split"] == np.where(test, "test", np.where(val, "val", "train"))).all()
    train = table[table["split"] == "train"]
    held_flaps, held_res = {*spec.test_flap, *spec.val_flap}, {*spec.test_re, *spec.val_re}
    assert not set(train[FLAP_COLUMN]) & held_flaps and not set(train["re"]) & held_res
    # every training flap angle and Re is trained at every other training value
    n_flaps, n_res = train[FLAP_COLUMN].nunique(), train["re"].nunique()
    assert train.groupby([FLAP_COLUMN, "re"]).ngroups == n_flaps * n_res
    polars = table.groupby([FLAP_COLUMN, "re"])["split"].first().value_counts().to_dict()
    assert polars == {"test": 44, "val": 36, "train": 64}


def test_without_val_keys_whole_flap_polars_are_held_out_at_random():
    spec = section_spec(val_flap=[], val_re=[], val_fraction=0.25)
    table = synthetic_table(spec)
    split = assign_splits(table, spec, seed=3)
    per_polar = pd.DataFrame({"flap": table[FLAP_COLUMN], "re": table["re"], "split": split})
    assert per_polar.groupby(["flap", "re"])["split"].nunique().max() == 1
    val = per_polar[per_polar["split"] == "val"].drop_duplicates(["flap", "re"])
    n_train_polars = (per_polar.drop_duplicates(["flap", "re"])["split"] != "test").sum()
    assert len(val) == round(0.25 * n_train_polars)
    assert val["flap"].nunique() == min(len(val), 10)  # spread over the 10 non-test flap angles first
    assert (assign_splits(table, spec, seed=3) == split).all()  # seeded


def test_the_sections_own_camber_and_thickness():
    camber, camber_pos, thickness = section_shape("s1223")
    # the UIUC database's figures for the S1223: 8.7 % camber near mid-chord, 12.1 % thickness
    assert camber == pytest.approx(0.087, abs=0.001) and 0.45 < camber_pos < 0.5
    assert thickness == pytest.approx(0.121, abs=0.001)
    camber, camber_pos, thickness = section_shape("naca0012")
    assert abs(camber) < 1e-4 and thickness == pytest.approx(0.12, abs=0.001)


# ---------------------------------------------------------------------------------------------------------------
# real XFOIL through the two data apps


@pytest.mark.xfoil
@pytest.mark.slow
def test_a_small_flapped_section_generates_and_prepares_end_to_end(make_cfg, tmp_path, capsys):
    overrides = [
        "dataset=section",
        "dataset.name=section_small",
        "dataset.coordinate_section.flap_deg=[0.0,10.0]",
        "dataset.re=[300000.0]",
        "dataset.alpha_min=-3.0",
        "dataset.alpha_max=2.0",
        "dataset.alpha_step=1.0",
        "dataset.test_flap=[10.0]",
        "dataset.val_flap=[]",
        "dataset.test_re=[]",
        "dataset.val_re=[]",
        "dataset.workers=2",
    ]
    cfg = make_cfg(*overrides)
    generated = data_app.main(cfg)
    out = capsys.readouterr().out
    cost_line = "dataset 'section_small': 2 polars, 12 points; estimated XFOIL cost"
    assert cost_line in out and out.index(cost_line) < out.index("polars_total")  # the cost first
    assert generated["polars_run"] == 2 and generated["polars_failed"] == 0
    raw = sorted(p.name for p in (tmp_path / "data" / "raw" / "section_small").iterdir())
    assert raw == ["manifest.json", "s1223_F0_Re300000_N9.pol", "s1223_F10_Re300000_N9.pol"]

    prepared = prepare_app.main(cfg)
    processed = tmp_path / "data" / "processed" / "section_small"
    tables = {name: pd.read_csv(processed / f"{name}.csv") for name in ("all", "train", "val", "test")}
    assert list(tables["all"].columns) == FLAPPED_COLUMNS and FLAPPED_COLUMNS != COLUMNS
    assert set(tables["test"][FLAP_COLUMN]) == {10.0} and set(tables["train"][FLAP_COLUMN]) == {0.0}
    assert tables["val"].empty  # one training polar: nothing to hold out
    assert (tables["all"]["airfoil"] == "s1223").all()
    camber, _, thickness = section_shape("s1223")
    assert np.allclose(tables["all"]["camber"], camber) and np.allclose(tables["all"]["thickness"], thickness)
    # the flap column is the polar's: 10 deg of flap adds lift at every angle both polars converged at, at least
    # 0.2 where the flow is attached (thin-airfoil theory: 0.67; -3 deg, the separated band, gained 0.09 here)
    both = tables["all"].pivot(index="alpha_deg", columns=FLAP_COLUMN, values="cl").dropna()
    attached = both[both.index >= -2]
    assert len(attached) >= 3 and (attached[10.0] > attached[0.0] + 0.2).all() and (both[10.0] > both[0.0]).all()

    report = pd.read_csv(processed / "cleaning_report.csv")
    assert list(report.columns[:5]) == ["airfoil", FLAP_COLUMN, "re", "ncrit", "split"]
    assert list(report["split"]) == ["train", "test"]
    assert (report["band_requested"] == 1).all()  # alpha -3 only: below separated_below_deg = -2
    dropped = report[["nan", "duplicate", "nonpositive_cd"]].sum(axis=1)
    assert (report["kept"] + report["outlier"] + report["not_converged"] + dropped == report["requested"]).all()
    band_rows = tables["all"]["alpha_deg"] < -2
    assert report["band_kept"].sum() + report["band_outlier"].sum() == band_rows.sum()
    for column in BAND_COLUMNS:
        assert prepared[f"points_{column}"] == report[column].sum()
    figures = tmp_path / "reports" / "figures"
    assert (figures / "prepare_section_small_polars.png").stat().st_size > 10_000
    assert (figures / "prepare_section_small_flaps.png").stat().st_size > 10_000


@pytest.mark.parametrize("name", ["paper", pytest.param("wing", marks=pytest.mark.slow)])
def test_the_naca_tables_keep_their_columns_and_bytes_and_count_no_band(name, tmp_path):
    spec = spec_of(dataset_yaml(name))
    result = prepare(spec, REPO / "data" / "raw" / name, tmp_path, seed=42)
    assert list(result.tables["all"].columns) == COLUMNS and FLAP_COLUMN not in result.report
    assert not any(c.startswith("band_") for c in result.report) and not any("band" in k for k in result.summary)
    for path in sorted(tmp_path.iterdir()):
        assert path.read_bytes() == (REPO / "data" / "processed" / name / path.name).read_bytes(), path.name
