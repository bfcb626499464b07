"""Validation held out by Reynolds number (``dataset.val_re``): the rule, its precedence and its checks, plus the
committed paper splits agreeing with conf/dataset/paper.yaml."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from aerorom.config import ConfigError, to_schema, validate
from aerorom.data.spec import DatasetConfig
from aerorom.data.splits import assign_splits

AIRFOILS = ["NACA0012", "NACA2412", "NACA4412"]
RES = [3e5, 5e5, 8e5, 1e6]


def polar_table(airfoils=AIRFOILS, res=RES, n_alpha=4) -> pd.DataFrame:
    return pd.DataFrame(
        [(a, r, x) for a in airfoils for r in res for x in range(n_alpha)], columns=["airfoil", "re", "alpha_deg"]
    )


def spec(**kw) -> DatasetConfig:
    return DatasetConfig(**{"name": "t", "airfoils": AIRFOILS, "re": RES, "test_re": [1e6], **kw})


def test_val_re_holds_out_every_polar_at_that_re():
    table = polar_table()
    split = assign_splits(table, spec(val_re=[8e5]), seed=0)
    assert set(table.loc[split == "val", "re"]) == {8e5}
    assert set(table.loc[split == "val", "airfoil"]) == set(AIRFOILS)  # every airfoil, whole polars
    assert (split[table["re"] == 8e5] == "val").all()
    assert (split[table["re"] == 1e6] == "test").all()
    assert set(table.loc[split == "train", "re"]) == {3e5, 5e5}


def test_val_re_split_ignores_seed_and_val_fraction():
    table = polar_table()
    reference = assign_splits(table, spec(val_re=[8e5]), seed=0).tolist()
    for seed, fraction in ((1, 0.25), (7, 0.0), (3, 0.6)):
        assert assign_splits(table, spec(val_re=[8e5], val_fraction=fraction), seed=seed).tolist() == reference
    # without val_re the old per-polar hold-out still applies (and differs: it mixes Re)
    by_polar = assign_splits(table, spec(val_fraction=0.25), seed=0)
    assert by_polar.tolist() != reference
    assert table.loc[by_polar == "val", "re"].nunique() > 1


def test_several_val_re_and_a_missing_polar():
    table = polar_table()
    table = table[~((table["airfoil"] == "NACA2412") & (table["re"] == 5e5))]  # a polar XFOIL could not solve
    split = assign_splits(table, spec(val_re=[5e5, 8e5]), seed=0)
    assert set(table.loc[split == "val", "re"]) == {5e5, 8e5}
    assert (split[table["re"] == 3e5] == "train").all()
    assert (split == "val").sum() == (len(AIRFOILS) * 2 - 1) * 4


@pytest.mark.parametrize(
    "val_re, problem",
    [
        ([9e5], r"val_re \[900000.0\] not in dataset.re"),
        ([1e6], "also in dataset.test_re"),
        ([3e5, 5e5, 8e5], "leaves no training Re"),
        ([8e5, 8e5], "val_re has repeated values"),
    ],
)
def test_schema_rejects_bad_val_re(val_re, problem):
    base = {"name": "t", "airfoils": ["NACA2412"], "re": RES, "test_re": [1e6]}
    with pytest.raises(ConfigError, match=problem):
        to_schema({**base, "val_re": val_re}, DatasetConfig, "dataset")


@pytest.mark.slow
def test_committed_paper_splits_follow_the_config(make_cfg):
    cfg = make_cfg("dataset=paper")
    paper = validate(cfg, {"dataset": DatasetConfig})["dataset"]
    assert paper.val_re == [8e5]
    processed = Path(__file__).resolve().parents[2] / "data" / "processed" / "paper"
    all_rows = pd.read_csv(processed / "all.csv")
    expected = assign_splits(all_rows, paper, seed=int(cfg.seed))
    assert all_rows["split"].tolist() == expected.tolist()
    val, train = pd.read_csv(processed / "val.csv"), pd.read_csv(processed / "train.csv")
    assert set(val["re"]) == {8e5} and set(train["re"]) == {3e5, 5e5}
    assert set(val["airfoil"]) == set(paper.airfoils)
